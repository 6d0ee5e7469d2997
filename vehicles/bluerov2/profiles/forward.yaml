description: surge at half demand for 60 s (the paper's full-model test, section 4.2)
segments:
  - duration: 60.0          # [s]
    demand: {surge: 0.5}    # normalised: 1 = the largest pure surge force
