# The paper's rule bases, transcribed once (Lin, Huang & Chuang 2005).
# Rows and columns are named by term; a cell names the consequent term of
# each output. test/test_rule_tables_match_paper.py pins every cell.

# Table 1: PFLC rules. The paper says the PFAC's table is "similar, not
# shown"; hfuzzy_nav uses the same table for both velocity loops.
velocity_loop:
  rows: theta        # angle of (e, De) after scaling, rad
  columns: r         # radius of (e, De) after scaling
  outputs: [u]
  header: [ZE, PS, PB]
  table:
    PB: [ZE, NM, NB]
    PM: [ZE, PM, PB]
    ZE: [ZE, PM, PB]
    NM: [ZE, NM, NB]
    NB: [ZE, NM, NB]

# Table 2: fuzzy steering rules, each cell "v_d, w_d".
fuzzy_steering:
  rows: phi          # bearing of the reference point seen from the robot, rad
  columns: d_e       # distance to the reference point, m
  outputs: [v_d, w_d]
  header: [ZE, PS, PM, PB]
  table:
    PB: ["ZE, ZE", "ZE, PS", "ZE, PM", "ZE, PB"]
    PM: ["ZE, ZE", "PS, PB", "PS, PM", "PM, PM"]
    PS: ["ZE, ZE", "PS, PM", "PM, PS", "PB, PS"]
    ZE: ["ZE, ZE", "PS, ZE", "PM, ZE", "PB, ZE"]
    NS: ["ZE, ZE", "PS, NM", "PM, NS", "PB, NS"]
    NM: ["ZE, ZE", "PS, NB", "PS, NM", "PM, NM"]
    NB: ["ZE, ZE", "ZE, NS", "ZE, NM", "ZE, NB"]
