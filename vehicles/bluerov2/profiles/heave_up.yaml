description: heave up at half demand for 20 s
segments:
  - duration: 20.0
    demand: {heave: 0.5}
