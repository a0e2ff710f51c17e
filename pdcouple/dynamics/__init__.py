"""Dynamics of the coupled bar (docs/dynamics.md): dispersion, reflection at a patch, explicit simulation.

``reflection`` solves the frequency-domain scattering problem exactly; ``simulate`` integrates
ρ ü = F − K u with central differences, the constraint rows eliminated; ``cli`` holds the
``pdcouple dispersion`` and ``pdcouple reflect`` commands; ``section`` reads a scene's
``[dynamics]`` section and ``kinds`` registers the products of the scene outputs ``energy``,
``reflection`` and ``spacetime`` (drawn by ``spacetime``). The dispersion relations themselves are
derived in :mod:`pdcouple.symbolic.dispersion`.
"""
