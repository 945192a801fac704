tuning:
  schedules:
    apple:
      h_raise_m: 0.1428
      t_raise_s: 2.197
      t_settle_s: 3.0
    cube:
      h_raise_m: 0.1099
      t_raise_s: 1.758
      t_settle_s: 3.0
    cylinder:
      h_raise_m: 0.2
      t_raise_s: 3.0
      t_settle_s: 3.0
    dice:
      h_raise_m: 0.1428
      t_raise_s: 2.197
      t_settle_s: 3.0
    egg:
      h_raise_m: 0.1428
      t_raise_s: 2.197
      t_settle_s: 3.0
    puck:
      h_raise_m: 0.1099
      t_raise_s: 1.758
      t_settle_s: 3.0
    sphere:
      h_raise_m: 0.1099
      t_raise_s: 1.758
      t_settle_s: 3.0
provenance:
  command: mantagrid experiment passing-schedules --repeats 1 --fabric-config src/mantagrid/data/fabric-draped-fitted.yaml
  rule: the first rung of Algorithm 1's ladder at which every attempt arrived
  complete:
    apple: true
    cube: true
    cylinder: false
    dice: true
    egg: true
    puck: true
    sphere: true
