# Scenario v1 of the intersection of DESIGN §2 (hmp/Intersection-v1, the default). Paths are relative to this file.
# Positions: {lane, pos_m}; pos_m counts from the lane's start, negative from its end, `end` = the lane's end.
# Ranges [lo, hi] are drawn uniformly per episode. World frame: junction centre (0, 0), x east, y north.
#
# v1 times every conflict to the host's arrival (docs/scenario.md): a moving vehicle waits, stopped, until
# its trigger fires, so a host that creeps meets the same conflict as one that drives at 5 m/s, and a host
# that waits is passed and can go on. Trigger kinds:
#   {kind: position, lane, pos_m}                       the host's rear axle passes that point (v0)
#   {kind: time_to_arrival, offset_s, min_distance_m, speed_floor_mps}
#       the host's time to arrival at the conflict point (where the vehicle's path first meets the host's
#       route), distance / max(speed, floor), falls to the vehicle's own travel time there plus offset_s
#       (drawn per episode; > 0: the host would arrive that much after the vehicle); at the latest when
#       the host's front is min_distance_m from the conflict point
#   {kind: time_gap, gap_s, min_distance_m, speed_floor_mps}
#       the host's time gap to the waiting vehicle (host front to its rear along the route, over
#       max(speed, floor)) falls below gap_s (drawn per episode); at the latest at min_distance_m
# The ranges are calibrated by `hmp bench calibrate` (README, "Scenario v1"): a traffic-blind host fails
# most moving conflicts at any speed from 2 to 5 m/s, a privileged yielding rule nearly always succeeds.
network:
  net_file: ../../sumo_net/intersection.net.xml
  sumocfg: ../../sumo_net/intersection.sumocfg

host:
  lanes: [S2C_1, C2W_1]            # south arm, left lane -> unprotected left turn -> west arm
  start: {lane: S2C_1, pos_m: -75} # 75 m before the stop line
  goal: {lane: C2W_1, pos_m: 70}   # 70 m after the junction: 165.7 m in all
  start_speed_mps: 0.0

subtasks:
  lane_change:                     # 1) a vehicle waiting in the adjacent (right) lane ahead cuts into the host's lane
    zone_end: {lane: S2C_1, pos_m: end}          # approach zone: up to the stop line
    presence_probability: 0.5
    move_probability: 0.5
    vehicle:
      legs:
        - {lanes: [S2C_0], from_m: 100, to_m: 150}
        - {lanes: [S2C_1, C2N_1], from_m: 165, to_m: 60}   # joined by a 15 m lane change; then straight on
      start_m: [42, 48]            # stopped 2-8 m before its lane change
      speed_mps: [1.5, 3.0]
      trigger: {kind: time_gap, gap_s: [1.5, 3.0], min_distance_m: 3.0, speed_floor_mps: 1.0}
  left_turn:                       # 2) oncoming traffic from the north goes straight across the host's turn
    zone_end: {lane: C2W_1, pos_m: 0}            # junction zone: until the host leaves the junction
    presence_probability: 0.5
    move_probability: 0.5
    vehicle:
      legs:
        - {lanes: [N2C_1, C2S_1], from_m: 0, to_m: 100}
      start_m: [125, 145]          # 44-64 m before the north stop line
      speed_mps: [6.0, 8.0]
      trigger: {kind: time_to_arrival, offset_s: [-2.0, 1.5], min_distance_m: 15.0, speed_floor_mps: 1.0}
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
      trigger: {kind: time_to_arrival, offset_s: [-1.5, 1.0], min_distance_m: 12.0, speed_floor_mps: 1.0}

# SUMO's own traffic around the host (hmp.env.background_section, docs/scenario.md#background-traffic): flows that
# SUMO inserts and drives itself (car-following, lane changes, junction right-of-way); the host and the
# subtask vehicles stay bridge-driven. `none` (no flows) is the paper's scenario and the default:
# gym.make("hmp/Intersection-v1", background="dense"), `hmp eval --run DIR --background dense`.
# N-S is the major road (netconvert: state M), E-W the minor one. A rate is vehs_per_hour (Poisson
# arrivals of that mean) or probability_per_s; the same reset seed gives the same traffic.
background:
  warmup_s: 40.0                   # SUMO runs the flows this long before the host and subtask vehicles are placed
  spawn_clearance_m: 30.0          # then removes background vehicles this close to their starts
  # every vtype drives at most max_speed_mps (SUMO's maxSpeed; default: the host's top speed, 12 m/s, the
  # observation box's bound; a larger value widens the box's other-vehicle speed bound to it)
  vtypes:
    krauss: {car_follow_model: Krauss, sigma: 0.5, speed_factor: 1.0, speed_dev: 0.1}   # SUMO's default car
    idm: {car_follow_model: IDM, speed_factor: 1.0, speed_dev: 0.1}
  densities:
    none: []
    light:                         # about 500 vehicles/h into the junction
      - {route: [N2C, C2S], vtype: krauss, vehs_per_hour: 130}
      - {route: [S2C, C2N], vtype: krauss, vehs_per_hour: 130}
      - {route: [E2C, C2W], vtype: krauss, vehs_per_hour: 70}
      - {route: [W2C, C2E], vtype: krauss, vehs_per_hour: 70}
      - {route: [N2C, C2E], vtype: krauss, vehs_per_hour: 20}
      - {route: [N2C, C2W], vtype: krauss, vehs_per_hour: 20}
      - {route: [S2C, C2W], vtype: krauss, vehs_per_hour: 20}
      - {route: [S2C, C2E], vtype: krauss, vehs_per_hour: 20}
      - {route: [E2C, C2S], vtype: krauss, vehs_per_hour: 15}
      - {route: [W2C, C2N], vtype: krauss, vehs_per_hour: 15}
    dense:                         # about 1,600 vehicles/h into the junction
      - {route: [N2C, C2S], vtype: krauss, vehs_per_hour: 400}
      - {route: [S2C, C2N], vtype: krauss, vehs_per_hour: 400}
      - {route: [E2C, C2W], vtype: krauss, vehs_per_hour: 200}
      - {route: [W2C, C2E], vtype: krauss, vehs_per_hour: 200}
      - {route: [N2C, C2E], vtype: krauss, vehs_per_hour: 60}
      - {route: [N2C, C2W], vtype: krauss, vehs_per_hour: 60}
      - {route: [S2C, C2W], vtype: krauss, vehs_per_hour: 60}
      - {route: [S2C, C2E], vtype: krauss, vehs_per_hour: 60}
      - {route: [E2C, C2S], vtype: krauss, vehs_per_hour: 40}
      - {route: [W2C, C2N], vtype: krauss, vehs_per_hour: 40}
      - {route: [E2C, C2N], vtype: krauss, vehs_per_hour: 40}
      - {route: [W2C, C2S], vtype: krauss, vehs_per_hour: 40}
