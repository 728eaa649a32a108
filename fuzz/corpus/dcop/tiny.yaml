name: tiny
objective: max
domains:
  d:
    values: [a, b, 1..3]
variables:
  x:
    domain: d
    initial_value: a
  y:
    domain: d
constraints:
  c:
    type: extensional
    variables: [x, y]
    default: 5
    values:
      2: a b | b a
      -1.5: 1 2
agents: [a1, a2]
