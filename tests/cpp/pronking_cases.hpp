#pragma once
/// @file
/// The pronking model (seed 000) and its pitch controller in the derivative test
/// factory of test_derivatives.cpp: sample states in every phase (with the legs in
/// the air part-way along their trajectories, so that the trajectory terms are
/// exercised), a point on every (phase, transition guard) pair, the apex section,
/// the controller at every event it acts on (and some it ignores), and two
/// return maps. Included by test_derivatives.cpp inside its namespace, after the
/// registry types.

inline stridemap::Vec pronking_p() {
  using stridemap::Pronking;
  stridemap::Pronking sys;
  Vec p = sys.initial_p();
  p[Pronking::kGammaB] = 0.15;
  p[Pronking::kGammaF] = 0.13;
  p[Pronking::kTauB] = -1.0;
  p[Pronking::kTauF] = -1.5;
  p[Pronking::kSwingAngleB] = -0.2;
  p[Pronking::kSwingAngleF] = -0.18;
  p[Pronking::kSwingRateB] = -3.0;
  p[Pronking::kSwingRateF] = -2.5;
  p[Pronking::kHadB] = 1.0;
  return p;
}

/// The steady controlled pronk at 0.7 m/s (commanded 0.8, apex 0.29 m; iterated to
/// ~1e-4): z = (y, theta, xd, thetad, gamma_b_td, gamma_f_td).
inline stridemap::Vec pronking_controlled_z() {
  return vec({0.2864, -0.0012, 0.7003, 0.0325, 0.1492, 0.1956});
}

inline ModelCase pronking_case() {
  using stridemap::Pronking;
  using stridemap::PronkPitchControl;
  auto sys = std::make_shared<Pronking>();
  ModelCase c;
  c.name = "Pronking";
  c.system = sys;
  c.has_energy = true;
  const Vec p = pronking_p();
  const double d = p[Pronking::kHalfHipSpacing], L = p[Pronking::kLegLength];
  const double k = p[Pronking::kStiffness], b = p[Pronking::kDamping];
  const double th = 0.03;
  auto hip = [&](int s, const Vec& x) {
    return std::make_pair(x[0] + s * d * std::cos(x[2]), x[1] + s * d * std::sin(x[2]));
  };
  // Stance samples: both toes ahead of the hips, legs compressed.
  Vec xs = vec({0.0, 0.23, th, 0.8, -0.3, 0.2, 0.1, 0.1});
  Vec pst = p;
  pst[Pronking::kToeB] = hip(-1, xs).first + 0.03;
  pst[Pronking::kToeF] = hip(+1, xs).first + 0.02;
  // Flight sample with both legs part-way along their trajectories.
  const Vec xf = vec({0.0, 0.28, th, 0.8, -0.3, 0.2, 0.02, 0.03});
  c.states = {{"flight, legs moving", Pronking::kFlight, xf, p},
              {"flight, legs positioned", Pronking::kFlight,
               vec({0.0, 0.28, th, 0.8, -0.3, 0.2, 0.06, 0.07}), p},
              {"stance_back", Pronking::kStanceB, xs, pst},
              {"stance_front", Pronking::kStanceF, xs, pst},
              {"double_stance", Pronking::kDouble, xs, pst}};

  // Touchdown of leg i (clock 0.04 s: the leg still moving) from phase `from`;
  // the other leg, if on the ground, compressed with its toe ahead.
  auto touchdown_point = [&](int leg, int from, Vec& x, Vec& q) {
    x = vec({0.0, 0.0, th, 0.8, -0.8, 0.3, 0.04, 0.04});
    q = p;
    double g, gd;
    Pronking::air_leg_angle(static_cast<Pronking::Leg>(leg), x, q, g, gd);
    const int s = leg == 0 ? -1 : 1;
    x[1] = L * std::cos(g) - s * d * std::sin(th);
    if (from != Pronking::kFlight) {
      const int so = -s;
      q[leg == 0 ? Pronking::kToeF : Pronking::kToeB] = hip(so, x).first + 0.02;
    }
  };
  auto add_touchdown = [&](int leg, int from, const std::string& label) {
    Vec x, q;
    touchdown_point(leg, from, x, q);
    c.transitions.push_back({label, sys->guard_touchdown(static_cast<Pronking::Leg>(leg)), from, x, q});
  };
  add_touchdown(0, Pronking::kFlight, "touchdown_back from flight");
  add_touchdown(1, Pronking::kFlight, "touchdown_front from flight");
  add_touchdown(1, Pronking::kStanceB, "touchdown_front from stance_back");
  add_touchdown(0, Pronking::kStanceF, "touchdown_back from stance_front");
  c.transitions.push_back({"apex from flight", sys->guard_apex(), Pronking::kFlight,
                           vec({0.0, 0.28, th, 0.8, 0.0, 0.2, 0.02, 0.03}), p});
  for (int leg = 0; leg < 2; ++leg) {
    Vec x = xf;
    x[6 + leg] = p[Pronking::kPositioningTime];
    c.transitions.push_back({std::string("positioned_") + (leg == 0 ? "back" : "front") + " from flight",
                             sys->guard_positioned(static_cast<Pronking::Leg>(leg)), Pronking::kFlight, x, p});
  }
  // Liftoff of leg i: the leg behind the hip at -0.2 rad, extending (ld > 0), with
  // the axial force k (L - l) - b ld = 0, i.e. l = L - b ld / k.
  auto add_liftoff = [&](int leg, int from, const std::string& label) {
    const int s = leg == 0 ? -1 : 1;
    Vec x = vec({0.0, 0.0, th, 0.8, 0.6, 0.3, 0.1, 0.1});
    const double gam = -0.2, ux = -std::sin(gam), uy = std::cos(gam);
    const double hvx = x[3] - s * d * std::sin(th) * x[5], hvy = x[4] + s * d * std::cos(th) * x[5];
    const double ld = ux * hvx + uy * hvy, l = L - b * ld / k;
    x[1] = l * uy - s * d * std::sin(th);
    Vec q = pst;
    q[leg == 0 ? Pronking::kToeB : Pronking::kToeF] = hip(s, x).first - l * ux;
    if (from == Pronking::kDouble)
      q[leg == 0 ? Pronking::kToeF : Pronking::kToeB] = hip(-s, x).first + 0.01;
    c.transitions.push_back({label, sys->guard_liftoff(static_cast<Pronking::Leg>(leg)), from, x, q});
  };
  add_liftoff(0, Pronking::kStanceB, "liftoff_back from stance_back");
  add_liftoff(1, Pronking::kStanceF, "liftoff_front from stance_front");
  add_liftoff(0, Pronking::kDouble, "liftoff_back from double_stance");
  add_liftoff(1, Pronking::kDouble, "liftoff_front from double_stance");

  Vec x_end = vec({0.3, 0.29, th, 0.8, 0.0, 0.1, 0.1, 0.12});
  Vec p_end = p;
  p_end[Pronking::kHadF] = 1.0;
  c.sections.push_back({sys->apex_section(), vec({0.29, 0.02, 0.8, 0.1, 0.15, 0.13}), p_end, x_end});

  // The controller (default gains, pitch control on and off, with pitch feedback) at its events.
  const int td_b = sys->guard_touchdown(Pronking::kBack), td_f = sys->guard_touchdown(Pronking::kFront);
  const int lo_b = sys->guard_liftoff(Pronking::kBack), lo_f = sys->guard_liftoff(Pronking::kFront);
  // A liftoff state near the controlled gait: legs behind, rising, one clock at 0.
  const Vec x_lo = vec({0.2, 0.245, 0.004, 0.75, 0.65, 0.1, 0.0, 0.003});
  Vec p_lo = pst;
  p_lo[Pronking::kSwingRateB] = -3.1;
  p_lo[Pronking::kSwingRateF] = -3.0;
  const std::vector<PolicyEvent> events = {
      {lo_b, Pronking::kFlight, x_lo, p_lo},   {lo_f, Pronking::kFlight, x_lo, p_lo},
      {lo_b, Pronking::kStanceF, x_lo, p_lo},  {lo_f, Pronking::kStanceB, x_lo, p_lo},
      {td_b, Pronking::kStanceB, xs, pst},     {td_f, Pronking::kStanceF, xs, pst},
      {td_b, Pronking::kDouble, xs, pst},      {td_f, Pronking::kDouble, xs, pst}};
  stridemap::PronkControlGains gains;
  c.policies.push_back({"PronkPitchControl",
                        std::make_shared<PronkPitchControl>(*sys, stridemap::PronkingParameters(), gains, true),
                        events});
  stridemap::PronkingParameters wrong;  // Fig 7: 10 % overestimates
  wrong.body_mass *= 1.1;
  wrong.stiffness *= 1.1;
  wrong.damping *= 1.1;
  c.policies.push_back({"PronkPitchControl(10% model error)",
                        std::make_shared<PronkPitchControl>(*sys, wrong, gains, true), events});
  stridemap::PronkControlGains fb = gains;  // the seed's law weighted, with pitch feedback
  fb.seed_law_gain = 0.6;
  fb.pitch_gain = 0.8;
  fb.pitch_rate_gain = 0.03;
  c.policies.push_back({"PronkPitchControl(pitch feedback)",
                        std::make_shared<PronkPitchControl>(*sys, stridemap::PronkingParameters(), fb, true),
                        events});
  c.policies.push_back({"PronkPitchControl(pitch control off)",
                        std::make_shared<PronkPitchControl>(*sys, stridemap::PronkingParameters(), gains, false),
                        events});
  return c;
}

