# The site of Gawel, Blum et al. (IROS 2019) as far as the paper describes it (Sec. IV-B, Fig. 4):
# three task walls A, B, C whose lateral HAL references are 1.7 m, 11.5 m and 4 m away, the floor
# as vertical reference, a floor at C that is inclined in reality but flat in the model, brick
# (not concrete) lateral references at B and C, unmodeled pipes, clutter and a window, and a
# 3x3 dot pattern at 50 mm spacing per location.
#
# Plan (map frame, metres): a 20 m x 16 m hall, walls listed counter-clockwise so that every
# wall's 'left' face is an inside face. A is on the south wall, B on the east wall, C on the
# north wall (over the inclined strip). Each task's lateral beam (laser_2, horizontal, along the
# task wall toward the wall's start) ends on a reference stub wall RA / RB / RC 1.7 / 11.5 / 4 m
# away.
#
# The reference stubs stand at 30 deg to the beam's normal incidence (Fig. 4 of the paper draws
# the references as separate red lines; our reading: they are not square to the task walls).
# Why it matters: against a plane square to the beam, a beam rotation error eps changes the
# range only to second order; at incidence a it changes it by d * tan(a) * eps, which grows
# with the reference distance d — the mechanism the paper suspects for B and C ("slight
# rotational errors in the external calibration of the laser distance sensors are magnified by
# these distances"). RA/RB/RC centre lines were computed so their beam-facing face passes
# through the point d metres from the dot along the beam, at beam height.
name: paper_site
description: Paper experiment site (3 task locations, references at 1.7 / 11.5 / 4 m).
seed: 2019
duration_s: 20.0
building:
  as_planned:
    generator:
      storey_height_m: 3.2
      walls:
        - {id: S, start: [0.0, 0.0], end: [20.0, 0.0], thickness_m: 0.3}
        - {id: E, start: [20.0, 0.0], end: [20.0, 16.0], thickness_m: 0.3}
        - {id: N, start: [20.0, 16.0], end: [0.0, 16.0], thickness_m: 0.3}
        - {id: W, start: [0.0, 16.0], end: [0.0, 0.0], thickness_m: 0.3}
        - {id: RA, start: [0.529, 0.0], end: [1.0134, 0.8396], thickness_m: 0.2}    # A's reference
        - {id: RB, start: [20.0, 1.829], end: [18.381, 2.7634], thickness_m: 0.2}   # B's reference
        - {id: RC, start: [12.172, 16.0], end: [11.4866, 14.814], thickness_m: 0.2} # C's reference
        - {id: M, start: [6.0, 6.0], end: [9.0, 6.0], thickness_m: 0.2}      # a free-standing wall
      columns:
        - {id: C1, center: [10.0, 8.0], size_m: [0.4, 0.4]}
        - {id: C2, center: [5.0, 11.0], size_m: [0.4, 0.4]}
      openings:
        - {id: door_W, wall: W, offset_m: 6.0, width_m: 1.2, top_m: 2.2}
  as_built:
    walls:
      RB: {roughness: brick, offset_m: 0.004}
      RC: {roughness: brick, rotation_deg: 0.08}
      E: {offset_m: 0.006, rotation_deg: 0.03}
      M: {offset_m: 0.02, rotation_deg: 0.5}
    floor:
      patches:
        # C's strip rises 0.3 deg toward the north wall (about 17 mm at C), flat in the model;
        # it ends at x = 12 m (a step of at most 17 mm there, against the RC stub)
        - {region_m: [0.15, 12.5, 12.0, 15.85], slope_deg: 0.3, uphill_deg: 90.0}
    openings:
      - {id: window_N, wall: N, offset_m: 15.0, width_m: 2.0, sill_m: 0.9, top_m: 2.2, kind: window}
    objects:
      - {kind: pipe, id: hvac_E, start: [19.7, 1.0, 2.7], end: [19.7, 15.0, 2.7], radius_m: 0.08}
      - {kind: pipe, id: hvac_S, start: [1.0, 0.3, 2.8], end: [18.0, 0.3, 2.8], radius_m: 0.1}
      - {kind: pipe, id: riser, start: [3.5, 0.3, 0.0], end: [3.5, 0.3, 3.2], radius_m: 0.05}
      - {kind: box, id: pallet, center: [8.0, 3.0, 0.08], size_m: [1.2, 0.8, 0.16], yaw_deg: 10.0}
      - {kind: box, id: bags, center: [14.0, 10.0, 0.3], size_m: [1.0, 0.6, 0.6], yaw_deg: -25.0}
      - {kind: box, id: formwork, center: [3.0, 13.0, 0.5], size_m: [2.0, 0.3, 1.0], yaw_deg: 0.0}
    dynamic_obstacles:
      # dropped on the A -> B -> C loop, 2.5 m ahead of the robot, during the loop phase
      - {id: trolley, appear_s: 0.0, center: [0.0, 0.0, 0.45], size_m: [0.7, 0.5, 0.9], on_path_ahead_m: 2.5}
robot:
  start: {x_m: 4.0, y_m: 3.0, yaw_deg: -90.0}
  calibration: ../../calibration/nominal.yaml
  # the uncalibrated head: beam rotation errors of the order the paper suspects (~0.15-0.3 deg)
  true_laser_errors:
    laser_0: {rotation_deg: [0.1, -0.12, 0.0], origin_offset_m: [0.0004, -0.0003, 0.0]}
    laser_1: {rotation_deg: [0.0, 0.15, 0.1], origin_offset_m: [-0.0003, 0.0, 0.0005]}
    laser_2: {rotation_deg: [0.25, 0.0, 0.12], origin_offset_m: [0.0, 0.0004, -0.0003]}
tasks:
  - {id: A, location: A, wall: S, side: left, u_m: 2.5, z_m: 1.0,
     pattern: {rows: 3, cols: 3, spacing_m: 0.05}}
  - {id: B, location: B, wall: E, side: left, u_m: 13.6, z_m: 1.0,
     pattern: {rows: 3, cols: 3, spacing_m: 0.05}}
  - {id: C, location: C, wall: N, side: left, u_m: 12.1, z_m: 1.0,
     pattern: {rows: 3, cols: 3, spacing_m: 0.05}}
mission:
  # the paper's experiment (Sec. IV-B): every dot approached from a random start several
  # metres away, then A -> B -> C loops with the trolley dropped on the path
  kind: experiment
  start_distance_m: [2.5, 4.0]
  dots_per_location: 9
  loops: 1
