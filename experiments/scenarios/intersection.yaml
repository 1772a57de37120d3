# The intersection of DESIGN §2 (replaces the paper's CARLA map, Fig. 3). Paths are relative to this file.
# Positions: {lane, pos_m}; pos_m counts from the lane's start, negative from its end, `end` = the lane's end.
# Ranges [lo, hi] are drawn uniformly per episode. World frame: junction centre (0, 0), x east, y north.
# The ranges below make a host that ignores traffic at 5 m/s collide in a clear share of the episodes in
# which each vehicle moves (measured by tests/env/test_subtasks.py).
network:
  net_file: ../../sumo_net/intersection.net.xml
  sumocfg: ../../sumo_net/intersection.sumocfg

host:
  lanes: [S2C_1, C2W_1]            # south arm, left lane -> unprotected left turn -> west arm
  start: {lane: S2C_1, pos_m: -75} # 75 m before the stop line
  goal: {lane: C2W_1, pos_m: 70}   # 70 m after the junction: 165.7 m in all
  start_speed_mps: 0.0

subtasks:
  lane_change:                     # 1) a vehicle in the adjacent (right) lane ahead cuts into the host's lane
    zone_end: {lane: S2C_1, pos_m: end}          # approach zone: up to the stop line
    presence_probability: 0.5
    move_probability: 0.5
    vehicle:
      legs:
        - {lanes: [S2C_0], from_m: 100, to_m: 140}
        - {lanes: [S2C_1, C2N_1], from_m: 155, to_m: 60}   # joined by a 15 m lane change; then straight on
      start_m: [20, 35]            # 6-21 m ahead of the host's start, in the right lane
      speed_mps: [2.0, 4.0]
  left_turn:                       # 2) oncoming traffic from the north goes straight across the host's turn
    zone_end: {lane: C2W_1, pos_m: 0}            # junction zone: until the host leaves the junction
    presence_probability: 0.5
    move_probability: 0.5
    vehicle:
      legs:
        - {lanes: [N2C_1, C2S_1], from_m: 0, to_m: 100}
      start_m: [125, 145]          # 44-64 m before the north stop line
      speed_mps: [6.0, 8.0]
      trigger: {lane: S2C_1, pos_m: 150}         # sets off when the host is 39 m from its stop line
  u_turn:                          # 3) a vehicle on the exit road turns around across the host's path
    zone_end: {lane: C2W_1, pos_m: 55}           # exit zone
    presence_probability: 0.5
    move_probability: 0.5
    vehicle:
      legs:
        - {lanes: [W2C_1], from_m: 100, to_m: 155}         # eastbound towards the junction ...
        - {lanes: [C2W_0], from_m: 34, to_m: 150}          # ... U-turn at x = -45 m into the westbound right lane
      start_m: [20, 40]
      speed_mps: [4.0, 6.0]
      trigger: {lane: C2W_1, pos_m: 0}           # sets off when the host leaves the junction
