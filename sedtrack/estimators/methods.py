"""The estimators' names and the paper's levels of eq. (3.2), without numpy, so that the
command line can offer them before any estimate is made (:mod:`sedtrack.estimators.workflow`
runs them)."""

#: Estimators of δ0/a from a sphere–plane fall, in the order they run.
ROUGHNESS_METHODS = ("paper", "lubrication", "exact")
#: Estimators of ξ0 from an inverted pair, in the order they run.
SEPARATION_METHODS = ("paper", "leading", "exact")
#: The paper's levels of eq. (3.2).
XI1, XI2 = 0.05, 0.10
