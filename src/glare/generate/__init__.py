"""Parametric assemblies with ground truth: relations, a feasible sequence, tolerance variants.

>>> from glare.generate import generate_assembly
>>> gen = generate_assembly("bolted", 7)                  # doctest: +SKIP
>>> len(gen.parts), gen.relations.counts()["screwed"]    # doctest: +SKIP

Families are listed in :data:`FAMILIES`. Each draws randomised dimensions, counts and
orientations, builds parts that touch but never overlap, and places the whole assembly
at a random rotation. :func:`generate_corpus` writes many, with ``index.csv``.
"""

from .builder import Builder, Generated, GenPart, TruthStep
from .checks import CheckReport, check_generated, sweep_blockers
from .corpus import assembly_seed, generate_assembly, generate_corpus, part_range, schedule
from .families import FAMILIES, Family
from .truth import read_truth, truth_plan, truth_to_dict
from .writer import write_generated

__all__ = [
    "Builder", "Generated", "GenPart", "TruthStep", "CheckReport", "check_generated", "sweep_blockers",
    "assembly_seed", "generate_assembly", "generate_corpus", "part_range", "schedule",
    "FAMILIES", "Family", "read_truth", "truth_plan", "truth_to_dict", "write_generated",
]
