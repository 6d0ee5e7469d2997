description: heave up for 10 s, hold 5 s, down for 10 s
segments:
  - {duration: 10.0, demand: {heave: 0.5}}
  - {duration: 5.0, demand: {heave: 0.0}}
  - {duration: 10.0, demand: {heave: -0.5}}
