"""The tables of seed 002 (the thesis) that the study compares with: the fixed points and
eigenvalues of Tables 4.1-4.4 (``data/minitaur_fixed_points.json``, its ``source`` field
citing them), the speeds of Table 4.2, the transition matrix of Table 4.4 and the Lyapunov
functions of Appendix B."""
import json
import pathlib
import re

import numpy as np

from ..._util import validate as check

__all__ = ["thesis_tables", "TABLE_4_2_SPEEDS", "TABLE_4_4", "APPENDIX_B", "appendix_b_quadratic"]


def thesis_tables():
    """The tables of seed 002 (the thesis), transcribed into ``data/minitaur_fixed_points.json``
    (its ``source`` field cites them): Tables 4.1-4.4, the fixed points (4.1) and the
    eigenvalues (4.2), (4.5), (4.6), (4.9)."""
    return json.loads((pathlib.Path(__file__).parent / "data" / "minitaur_fixed_points.json").read_text())


TABLE_4_2_SPEEDS = (0.8, 1.15, 1.2, 1.4, 1.6, 1.75, 2.05, 2.25)


#: Table 4.4 of the thesis: T[i][j] = 1 if the fixed point of speed i lies in the
#: estimated basin of speed j (rows "from", columns "to"), None on the diagonal.
TABLE_4_4 = [[None, 1, 1, 1, 0, 0, 0, 0], [1, None, 1, 1, 1, 1, 1, 0], [1, 1, None, 1, 1, 1, 1, 1],
             [1, 1, 1, None, 1, 1, 1, 1], [0, 1, 1, 1, None, 1, 1, 1], [0, 1, 1, 1, 1, None, 1, 1],
             [0, 1, 1, 1, 1, 1, None, 1], [0, 1, 1, 1, 1, 1, 1, None]]

#: Appendix B: the thesis' V (in dx of (B.1)) and rho per speed, transcribed from the
#: seed. B.1.7 (2.05 m/s) is garbled by the extraction (terms repeated); the reading
#: kept is the one with each of the 21 quadratic monomials once, in the order of the
#: other speeds. B.1.8 (2.25 m/s) has no rho in the seed (the text ends): None.
APPENDIX_B = {
    0.8: ("1.7346x1^2 + 0.9881x1x2 + 0.0964x1x3 + 0.0242x1x4 - 0.0033x1x5 - 0.0034x1x6 + 2.1354x2^2 "
          "- 2.4055x2x3 - 0.0201x2x4 + 0.1507x2x5 + 0.1644x2x6 + 0.7986x3^2 + 0.0283x3x4 - 0.0855x3x5 "
          "- 0.1308x3x6 + 0.0009x4^2 + 0.0001x4x5 - 0.0053x4x6 + 0.0034x5^2 + 0.0030x5x6 + 0.0089x6^2",
          0.4967),
    1.15: ("4.1045x1^2 + 0.3979x1x2 + 1.1558x1x3 + 0.1064x1x4 - 0.0757x1x5 - 0.2321x1x6 + 34.2965x2^2 "
           "- 31.4145x2x3 - 0.5016x2x4 + 1.5290x2x5 + 2.6369x2x6 + 7.9219x3^2 + 0.2649x3x4 - 0.7448x3x5 "
           "- 1.2932x3x6 + 0.0060x4^2 - 0.0067x4x5 - 0.0411x4x6 + 0.0219x5^2 + 0.0477x5x6 + 0.0797x6^2",
           10.0017),
    1.2: ("11.1406x1^2 + 0.7988x1x2 + 1.1119x1x3 + 0.2398x1x4 - 0.1344x1x5 - 0.5801x1x6 + 11.3877x2^2 "
          "- 9.2611x2x3 - 0.0795x2x4 + 0.1334x2x5 + 0.3979x2x6 + 2.0621x3^2 + 0.0485x3x4 - 0.0734x3x5 "
          "- 0.2034x3x6 + 0.0025x4^2 - 0.0135x4x6 + 0.0024x5^2 + 0.0012x5x6 + 0.0188x6^2",
          1.1672),
    1.4: ("9.8643x1^2 - 2.5453x1x2 - 1.6771x1x3 + 0.4351x1x4 + 0.0530x1x5 - 1.2303x1x6 + 9.4908x2^2 "
          "+ 1.7415x2x3 + 0.4101x2x4 + 0.0453x2x5 - 1.1331x2x6 + 3.4662x3^2 + 0.0758x3x4 - 0.1672x3x5 "
          "- 0.2725x3x6 + 0.0362x4^2 + 0.0666x4x5 - 0.1760x4x6 + 0.0665x5^2 - 0.1235x5x6 + 0.2242x6^2",
          9.0646),
    1.6: ("45.3577x1^2 - 3.3951x1x2 - 4.8180x1x3 + 1.6975x1x4 - 0.2389x1x5 - 4.9018x1x6 + 39.9887x2^2 "
          "- 12.7119x2x3 + 0.1054x2x4 - 2.6116x2x5 - 1.4078x2x6 + 8.4207x3^2 - 0.1828x3x4 - 0.0941x3x5 "
          "+ 0.5707x3x6 + 0.0555x4^2 + 0.0870x4x5 - 0.2876x4x6 + 0.1361x5^2 - 0.1392x5x6 + 0.3911x6^2",
          9.3400),
    1.75: ("6.5988x1^2 + 0.8922x1x2 - 3.5576x1x3 + 0.3827x1x4 - 0.0148x1x5 - 1.1418x1x6 + 7.6774x2^2 "
           "+ 3.6869x2x3 + 0.2386x2x4 - 0.2398x2x5 - 0.7082x2x6 + 6.3716x3^2 - 0.1452x3x4 - 0.2902x3x5 "
           "+ 0.4476x3x6 + 0.0253x4^2 + 0.0471x4x5 - 0.1322x4x6 + 0.0515x5^2 - 0.1013x5x6 + 0.1777x6^2",
           9.7076),
    2.05: ("14.1960x1^2 - 0.5034x1x2 - 8.6085x1x3 + 0.8133x1x4 + 0.0881x1x5 - 2.3529x1x6 + 37.4264x2^2 "
           "- 6.3309x2x3 + 0.3208x2x4 - 1.3220x2x5 - 0.7782x2x6 + 7.1070x3^2 - 0.5347x3x4 - 0.3333x3x5 "
           "+ 1.5933x3x6 + 0.0267x4^2 + 0.0329x4x5 - 0.1520x4x6 + 0.0534x5^2 - 0.0823x5x6 + 0.2188x6^2",
           25.0002),
    2.25: ("2.8539x1^2 + 0.8429x1x2 - 1.3206x1x3 + 0.1346x1x4 - 0.0346x1x5 - 0.3754x1x6 + 2.1275x2^2 "
           "- 1.1468x2x3 + 0.0873x2x4 + 0.0506x2x5 - 0.2142x2x6 + 2.0377x3^2 - 0.0991x3x4 - 0.0692x3x5 "
           "+ 0.3227x3x6 + 0.0059x4^2 + 0.0066x4x5 - 0.0347x4x6 + 0.0082x5^2 - 0.0169x5x6 + 0.0516x6^2",
           None),
}

_TERM = re.compile(r"([+-]?)\s*([0-9.]+)x(\d)(?:\^2|x(\d))")


def appendix_b_quadratic(speed):
    """``(S, rho)`` of Appendix B at ``speed`` (m/s): V(dx) = dx' S dx (S symmetric,
    cross terms halved); rho is None for 2.25 m/s (missing in the seed)."""
    text, rho = APPENDIX_B[check.choice("speed", speed, sorted(APPENDIX_B))]
    S = np.zeros((6, 6))
    seen = set()
    for sign, c, i, j in _TERM.findall(text):
        v = float(c) * (-1.0 if sign == "-" else 1.0)
        i = int(i) - 1
        j = i if not j else int(j) - 1
        if (i, j) in seen:
            raise ValueError(f"Appendix B {speed}: term x{i + 1}x{j + 1} twice")
        seen.add((i, j))
        if i == j:
            S[i, i] = v
        else:
            S[i, j] = S[j, i] = 0.5 * v
    return S, rho
