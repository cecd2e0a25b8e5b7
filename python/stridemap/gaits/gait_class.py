"""Gait classes: what kind of gait a periodic orbit is, from its phase sequence.

A stride visits the model's phases in some order; two orbits of the same model are
the same kind of gait when they visit the same cycle of phases. The class of a gait is
that cycle written once, from the rotation that sorts first (so that it does not depend
on the section the stride starts from):

- the bound of seed 003 (stance anterior, flight, stance posterior, flight) is
  ``("flight", "stance_anterior", "flight", "stance_posterior")``;
- a bound whose stances overlap, ``("double_stance", "stance_posterior", "flight",
  "stance_anterior")``, is another class;
- so is an orbit whose anterior leg has two stances in one stride.

Each model's traits name its nominal classes (``ModelTraits.nominal_phases``: the seed's
gait); :func:`~stridemap.find_gait`, :func:`~stridemap.find_gaits` and
:func:`stridemap.sweep.gaits` accept only those unless told otherwise with ``phases=``:

- ``"nominal"`` (the default): the traits' nominal classes (any class for a model whose
  traits name none);
- ``None``: any class;
- a sequence of phase names: that class;
- a list of such sequences: any of those classes.
"""
from .._util import validate as check
from ..maps.traits import traits_of

__all__ = ["gait_class", "format_class", "accepted_classes", "class_accepted"]


def gait_class(phases):
    """The class of a stride that visits ``phases`` (phase names in order, the last
    phase the one the stride ends in): the cycle of phases, consecutive repeats merged,
    the closing repeat of the first phase dropped, from its first rotation in sorted
    order. A tuple of phase names."""
    if isinstance(phases, str) or not hasattr(phases, "__iter__"):
        raise TypeError(f"phases: expected a sequence of phase names, got {phases!r}")
    seq = []
    for p in phases:
        if not isinstance(p, str):
            raise TypeError(f"phases: expected phase names (str), got {p!r} in {phases!r}")
        if not seq or seq[-1] != p:
            seq.append(p)
    if not seq:
        raise ValueError("phases: expected at least one phase name, got none")
    while len(seq) > 1 and seq[-1] == seq[0]:
        seq.pop()
    return min(tuple(seq[i:] + seq[:i]) for i in range(len(seq)))


def format_class(cls):
    """A gait class as text: its phases joined by ``" > "``."""
    return " > ".join(cls)


def accepted_classes(model, phases="nominal"):
    """The gait classes that ``phases`` accepts for ``model`` (see the module): a
    frozenset of classes, or ``None`` for any class. Phase names are checked against
    ``model.phase_names`` (``ValueError`` naming ``phases``)."""
    if phases is None:
        return None
    if isinstance(phases, str):
        if phases != "nominal":
            raise ValueError(f"phases: expected 'nominal', None, a sequence of phase names or a list of them, "
                             f"got {phases!r}")
        nominal = traits_of(model).nominal_phases
        return frozenset(gait_class(c) for c in nominal) if nominal else None
    if not hasattr(phases, "__iter__"):
        raise TypeError(f"phases: expected 'nominal', None, a sequence of phase names or a list of them, "
                        f"got {phases!r}")
    items = list(phases)
    if not items:
        raise ValueError("phases: expected at least one phase name or class, got an empty sequence")
    groups = [items] if all(isinstance(p, str) for p in items) else items
    known = list(model.phase_names)
    out = set()
    for g in groups:
        if isinstance(g, str) or not hasattr(g, "__iter__"):
            raise TypeError(f"phases: expected a sequence of phase names or a list of them, got {phases!r}")
        for name in g:
            if not isinstance(name, str):
                raise TypeError(f"phases: expected phase names (str), got {name!r} in {phases!r}")
            check.choice("phases", name, known)
        out.add(gait_class(g))
    return frozenset(out)


def class_accepted(cls, accepted):
    """Whether the class ``cls`` is one of ``accepted`` (``None``: any)."""
    return accepted is None or cls in accepted
