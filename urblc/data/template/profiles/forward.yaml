description: half surge for 20 s, a turn to the left, then stop
segments:
  - {duration: 2.0, demand: {surge: [0.0, 0.5]}}   # ramp up over 2 s
  - {duration: 18.0, demand: {surge: 0.5}}         # half surge
  - {duration: 10.0, demand: {surge: 0.3, yaw: 0.1}}  # a left turn, about two thirds of a circle
  - {duration: 5.0, demand: {}}                    # coast
