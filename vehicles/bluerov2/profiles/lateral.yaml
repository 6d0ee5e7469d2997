description: sway to the left (+y) at half demand for 30 s
segments:
  - duration: 30.0
    demand: {sway: 0.5}
