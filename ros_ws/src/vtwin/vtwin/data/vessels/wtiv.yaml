schema: vessel/1
name: wtiv
description: >-
  Wind-turbine installation vessel (jack-up), full load, transit / DP condition,
  legs fully retracted into four leg-spudcan wells.
source: >-
  Xiahou et al., Appl. Sci. 2025, 15, 12701 (../shared/reference/001_d0cec220d5bc6832.txt):
  Table 1 (particulars), Table 2 (measurement points), section 2.3 (mooring). Hull lines,
  well size and mooring stiffness are not published: our choices, marked below.

environment:
  water_density_kg_m3: 1025.0   # seawater (the paper gives displacement in t; 1025 assumed)
  gravity_m_s2: 9.81
  # towing tank 5 m deep at scale 1:35 (section 2.1) = 175 m: deep water for the waves that
  # matter (kh = w^2 h / g > 2.4 at the roll natural frequency 0.37 rad/s, tanh kh > 0.98), and
  # finite-depth BEM costs about 5x the time here, so the reference database is deep-water.
  water_depth_m: .inf

hull:
  length_between_perpendiculars_m: 125.0   # Table 1: Lwl 125 m (LOA 126 m)
  # Hull lines: ours. A box-like jack-up hull: Lwl 125 m, B 50 m, D 10 m (Table 1), flat
  # bottom with a bilge radius, raked bow, rising aft bottom; parameters fitted to Table 1's
  # displacement and LCG by scripts/make_reference_hulls.py (which writes the block below).
# >>> generated offsets
  # fitted parameters: bow taper from x = 102.37 m, aft bottom rising 4 m over the aft
  # 36.69 m, bilge radius 2.5 m (scripts/make_reference_hulls.py)
  # fit: hull minus open wells V = 31737 m^3 (Table 1: 32,530 t / 1.025 = 31,737 m^3), LCB 62.50 m (LCG 62.5 m)
  offsets:
    stations_x_m: [0, 6.11545, 12.2309, 18.3463, 24.4618, 30.5772, 36.6927, 46.0751, 55.4576, 64.84, 74.2225, 83.6049, 92.9874, 102.37, 105.199, 108.027, 110.856, 113.685, 116.514, 119.342, 122.171, 125]
    waterlines_z_m: [0, 0.775, 1.55, 2.325, 3.1, 3.875, 4.65, 5.425, 6.2, 7.46667, 8.73333, 10]
    half_breadths_m:  # one row per station, one column per waterline
      - [0, 0, 0, 0, 0, 0, 23.631, 24.538, 24.964, 25, 25, 25]
      - [0, 0, 0, 0, 22.613, 23.887, 24.681, 24.994, 25, 25, 25, 25]
      - [0, 0, 0, 22.787, 24.005, 24.743, 25, 25, 25, 25, 25, 25]
      - [0, 0, 22.764, 23.99, 24.735, 24.999, 25, 25, 25, 25, 25, 25]
      - [0, 22.51, 23.817, 24.643, 24.988, 25, 25, 25, 25, 25, 25, 25]
      - [0, 23.405, 24.403, 24.92, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [22.5, 23.81, 24.639, 24.988, 25, 25, 25, 25, 25, 25, 25, 25]
      - [0, 23.448, 24.316, 24.704, 24.727, 24.727, 24.727, 24.727, 24.727, 24.727, 24.727, 24.727]
      - [0, 22.346, 23.33, 23.834, 23.906, 23.906, 23.906, 23.906, 23.906, 23.906, 23.906, 23.906]
      - [0, 20.446, 21.624, 22.322, 22.539, 22.539, 22.539, 22.539, 22.539, 22.539, 22.539, 22.539]
      - [0, 0, 19.104, 20.073, 20.561, 20.625, 20.625, 20.625, 20.625, 20.625, 20.625, 20.625]
      - [0, 0, 0, 16.956, 17.793, 18.15, 18.164, 18.164, 18.164, 18.164, 18.164, 18.164]
      - [0, 0, 0, 12.804, 14.067, 14.85, 15.152, 15.156, 15.156, 15.156, 15.156, 15.156]
      - [0, 0, 0, 0, 9.176, 10.463, 11.269, 11.594, 11.602, 11.602, 11.602, 11.602]
      - [0, 0, 0, 0, 0, 0, 6.131, 7.038, 7.464, 7.5, 7.5, 7.5]
# <<< generated offsets

loading:
  draft_m: 6.2                  # Table 1: design draught 6.2 m
  displacement_t: 32530         # Table 1
  cog_m: [62.5, 0.0, 20.1]      # Table 1: LCG 62.5 m, VCG 20.1 m (on the centreline)
  radii_of_gyration_m: [26.87, 43.84, 40.25]   # Table 1: Rxx, Ryy, Rzz
  free_dofs: [surge, sway, heave, roll, pitch, yaw]

damping:
  # Table 6: decay-test damping coefficient mu = 0.0504 = (1/pi) ln(phi_n / phi_n+1) of
  # successive peaks and troughs, i.e. the total fraction of critical damping. The viscous part
  # added here is 0.0504 minus the BEM radiation part at the roll natural frequency (about
  # 0.005, see docs/validation.md, which prints the twin's total).
  roll_linear_fraction_critical: 0.045

mooring:
  description: >-
    Four soft horizontal lines at CoG height (section 2.3). Stiffness not published: chosen for
    surge/sway/yaw natural periods of about 100 s full scale (the paper: > 15 s model, > 89 s
    full scale): k = m (2 pi / 100 s)^2, k_yaw = m Rzz^2 (2 pi / 100 s)^2.
  horizontal_stiffness: {surge_N_m: 1.284e5, sway_N_m: 1.284e5, yaw_N_m_rad: 2.081e8}

wells:
  # Four leg-spudcan wells, centred on the jacking-case guides of Table 2 (P3 fwd at
  # x 97.7 m, |y| 20.8 m; P4 aft at x 22.5 m, |y| 12.15 m), mirrored to both sides.
  # Size 7 m x 7 m: our choice (not published); sensitivity in docs/validation.md.
  - {name: fwd_port, center_m: [97.7, 20.8], size_m: [7.0, 7.0], open_bottom: true}
  - {name: fwd_stbd, center_m: [97.7, -20.8], size_m: [7.0, 7.0], open_bottom: true}
  - {name: aft_port, center_m: [22.5, 12.15], size_m: [7.0, 7.0], open_bottom: true}
  - {name: aft_stbd, center_m: [22.5, -12.15], size_m: [7.0, 7.0], open_bottom: true}

points:                          # Table 2 (x from #0 = AP, y +ve port, z from baseline)
  cog: [62.5, 0.0, 20.1]
  P1_main_crane_rest: [109.9, 5.85, 32.5]
  P2_aux_crane_rest: [24.0, -27.3, 28.0]
  P3_fwd_jacking_guide: [97.7, -20.8, 20.4]
  P4_aft_jacking_guide: [22.5, 12.15, 20.4]
  P5_helideck: [120.0, -20.8, 29.5]

legs:
  description: >-
    Four legs in the leg-spudcan wells (their centres are the well centres above). Length: the
    paper's "leg lengths exceeding 120 m". Stiffnesses and site depth are not published: our
    choices, each a leg in series with the seabed under a 15 m spudcan on medium sand (shear
    modulus G 10 MPa, Poisson 0.3, radius R 7.5 m; elastic half-space springs). k_h: a 50 m
    cantilever (40 m water + hull and guide) of a 9 m x 0.1 m steel tube, 3 EI / L^3 = 1.4e8 N/m,
    in series with the soil's 32 (1 - nu) G R / (7 - 8 nu) = 3.7e8 N/m: 1.0e8 N/m. k_v: a
    jacking system of about 2e9 N/m in series with the soil's 4 G R / (1 - nu) = 4.3e8 N/m:
    3.5e8 N/m. Used only by the DP jack-down impact estimate (vtwin.dynamics.leg_impact, docs/operations.md).
  positions_m:
    fwd_port: [97.7, 20.8]
    fwd_stbd: [97.7, -20.8]
    aft_port: [22.5, 12.15]
    aft_stbd: [22.5, -12.15]
  length_m: 120.0
  site_water_depth_m: 40.0      # our choice: a North Sea wind-farm depth (the vessel works to > 70 m)
  k_h_N_m: 1.0e8
  k_v_N_m: 3.5e8

clearance_points:                # relative wave elevation watched here (our choice; docs/operations.md)
  deck_edge_port_mid: [62.5, 25.0, 10.0]    # main deck at side, midship (D 10 m, Table 1)
  deck_edge_stbd_mid: [62.5, -25.0, 10.0]
  deck_edge_bow: [125.0, 0.0, 10.0]
  deck_edge_stern: [0.0, 0.0, 10.0]

hydrodynamics:
  omega_rad_s: {min: 0.1, max: 2.0, n: 20, refine: [0.25, 0.6, 8]}   # A, B, X are smooth: RAOs are solved on a 400-point interpolated grid
  wave_directions_deg: [0, 15, 30, 45, 60, 75, 90, 105, 120, 135, 150, 165, 180]
  panel_size_m: 3.0             # hull panels 3 x 1.5 m: radius 1.7 m < lambda/8 at 2.0 rad/s (lambda 15.4 m);
                                # capytaine's lid panels are larger (radius up to 3.8 m): it warns above 1.5 rad/s
