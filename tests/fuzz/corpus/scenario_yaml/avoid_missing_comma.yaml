verb: avoid
start:
  - name: person
    className: agent
    attributes: {x: 20, y: 20, heading: 2}
  - name: enemy
    className: agent
    attributes: {x: 80, y: 80}
  - name: place
    className: obstacle
    attributes: {x: 60, y: 20, radius: 0.5}
actions: [person 1000, person 1000 person 0010, person 0001]
