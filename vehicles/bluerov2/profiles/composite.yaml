description: 3-D manoeuvre - accelerate, descending left helix, climbing sidestep, stop
segments:
  - {duration: 5.0, demand: {surge: [0.0, 0.5]}}                      # ramp up
  - {duration: 20.0, demand: {surge: 0.5, yaw: 0.2, heave: -0.3}}     # descending helix
  - {duration: 10.0, demand: {sway: -0.4, heave: 0.3}}                # climb while moving right
  - {duration: 5.0, demand: {surge: [-0.3, 0.0]}}                     # brake
  - {duration: 5.0, demand: {}}                                       # coast
