"""What a person looks at: Rerun recordings (:mod:`.rerun`) and matplotlib figures
(:mod:`.figures`). The only layer that imports rerun or matplotlib."""
