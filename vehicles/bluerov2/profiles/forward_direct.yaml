description: the four horizontal thrusters at u = 0.3 each (per-thruster commands, no allocation)
segments:
  - duration: 30.0
    thrusters: {t1: 0.3, t2: 0.3, t3: 0.3, t4: 0.3}
