---
start:
  - name: person
    className: agent
    attributes: {x: 50, y: 55, heading: -3, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.25}
  - name: place
    className: obstacle
    attributes: {x: 45, y: 50, heading: 0, vx: 0, vy: 0, vtheta: 0, shape-type: circle, radius: 0.5}
actions: [person 0100, person 1000,
          person 0001]
---
start:
  - name: person
    className: agent
    attributes: {x: 10, y: 10}
actions: []
