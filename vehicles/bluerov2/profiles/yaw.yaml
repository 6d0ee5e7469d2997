description: yaw to the left (counter-clockwise seen from above) at 0.2 demand for 30 s
segments:
  - duration: 30.0
    demand: {yaw: 0.2}
