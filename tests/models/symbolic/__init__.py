"""Two of the seeds' models declared with :mod:`stridemap.symbolic`, as a user would write
them: the SLIP (:mod:`.slip`) and the Scout II bounding model (:mod:`.bounding`). Each
reproduces its hand-written C++ model (cpp/src/models/) piece by piece: the same states,
parameters, internal slots, phases, guards, resets, failure guards and sections, so that
tests/python/test_symbolic_seeds.py can compare the generated return maps with the
hand-written ones.
"""
