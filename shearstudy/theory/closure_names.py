"""The names of the kinetic-theory closures and their parameters, free of numpy so that the CLI can list them
without importing the theory (docs/closures.md; the models are in :mod:`shearstudy.theory.kinetic`)."""

#: the closures :func:`shearstudy.theory.kinetic.get_closure` accepts
CLOSURES = ("paper", "enskog", "garzo-dufty", "ekt", "measured-cooling", "dem-calibrated")

#: the ``closure_params`` each closure takes
PARAMS = {"paper": (), "enskog": (), "garzo-dufty": (), "ekt": ("c",), "measured-cooling": ("mu",),
          "dem-calibrated": ("mu",)}

def friction_params(mu: float) -> dict:
    """``closure_params`` for every closure that takes the contact law's friction μ (a study passes its case's)."""
    return {name: {"mu": mu} for name, keys in PARAMS.items() if "mu" in keys}


#: default correlation-length coefficient c of the ``ekt`` closure (docs/closures.md §4)
EKT_C = 1.0
