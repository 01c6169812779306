"""Closed-loop simulation of PD+FF, SFC+FF and SFC+ANN (paper section 6.5) with CasADi: typed inputs
(:mod:`.spec`), control laws (:mod:`.control`), NN pre-training (:mod:`.pretrain`), the loaded setup
(:mod:`.setup`), Runge-Kutta steps (:mod:`.integrators`), the closed loop (:mod:`.loop`), unrolling
and JIT compilation (:mod:`.compile`), metrics (:mod:`.metrics`), runs and results (:mod:`.run`) and
figures (:mod:`.plots`)."""
