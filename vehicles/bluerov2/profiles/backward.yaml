description: surge backwards at half demand for 30 s
segments:
  - duration: 30.0
    demand: {surge: -0.5}
