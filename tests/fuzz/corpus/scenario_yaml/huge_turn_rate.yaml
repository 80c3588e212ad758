start:
  - name: person
    className: agent
    attributes: {x: 50, y: 50, heading: 0, vx: 0, vy: 0, vtheta: 1e39}
  - name: place
    className: obstacle
    attributes: {x: 60, y: 50, radius: 0.5}
