"""shearstudy: the rheology of a sheared 2D granular gas (Saitoh & Hayakawa, PRE 75, 021302, 2007).

Data flows one way:
scene (``scene``) -> deck (``deck``) -> run (``run``, ``sampling``) -> profiles (``profiles``, ``dumps``);
kinetic theory (``kinetic``) -> steady state (``steady``) and hydrodynamics (``hydro``);
the command line (``cli``) on top.

Units everywhere are the paper's (Eq. 19): lengths σ, time 2σ/U, velocity U/2,
temperature U²/8, unless a docstring says otherwise.
"""

__version__ = "0.1.0"
