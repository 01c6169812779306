"""The paper's sufficient stability conditions: the Lyapunov derivation (:mod:`.lyapunov`), the
inputs of the conditions from the constants (:mod:`.inputs`), the conditions (63), (78a), (78b),
(80), the feasible gamma set and the verdict (:mod:`.conditions`), and what would have to change
(:mod:`.whatif`)."""
