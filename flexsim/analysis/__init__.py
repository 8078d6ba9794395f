"""Studies built on runs and models: the chain against the FE model (:mod:`.crosscheck`), the
experiment's sampled loop linearised (:mod:`.sampled_stability`), the comparison of
:command:`flexsim compare` (:mod:`.comparison`) and Chapter 3's placement and gain design
(:mod:`.design`)."""
