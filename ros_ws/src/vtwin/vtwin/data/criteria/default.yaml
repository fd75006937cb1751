# Seakeeping criteria shipped with vtwin (schema criteria/1; docs/criteria.md).
# Every number carries its source. Limits are converted to SI on load ("g" = 9.80665 m/s^2,
# the standard gravity of ISO 80000-3). Locations: "vessel" (rigid-body DOFs) or a glob on
# the vessel's point names ("*" = every point). Statistics: rms (about the mean),
# significant (2 rms), max_abs, msi_ohanlon, msi_iso (percent), mii_rate (per minute).
schema: criteria/1
description: >-
  Operation modes of the WTIV digital twin: NORDFORSK 1987 task criteria, the WTIV paper's
  Table 10 (ocean transit, coastal transit, DP and installation), motion sickness incidence,
  motion-induced interruptions for deck work, and project limits for DP jack-down, the crane
  boom rests and the helideck.
warn_fraction:
  value: 0.8
  source: >-
    project choice: WARN at 80 % of a limit gives an operator on a 20-min window some
    lead before the limit (docs/criteria.md)

modes:
  # ------------------------------------------------------------------ NORDFORSK 1987
  nordforsk_light_manual_work:
    description: Light manual work (NORDFORSK 1987 task criteria), everywhere on board.
    source: &nordforsk >-
      NORDFORSK (1987) Assessment of ship performance in a seaway, Nordic co-operative
      project (Trondheim: MARINTEK), criteria by type of work as quoted in Faltinsen (1990)
      Sea loads on ships and offshore structures, Table 8.2 (RMS vertical acceleration, RMS
      lateral acceleration, RMS roll); the same table is the basis of Table 10 of Xiahou et
      al. (2025)
    criteria:
      - id: vertical_acc_rms
        location: "*"
        channel: acc_z
        statistic: rms
        limit: {value: 0.20, unit: g, source: *nordforsk}
        note: &nordforsk_note >-
          Faltinsen's Table 8.2 values as recalled; not re-read from the book here (not in
          the searchable corpora). Applied at every point (the criterion is for where the work
          is done).
      - id: lateral_acc_rms
        location: "*"
        channel: acc_y
        statistic: rms
        limit: {value: 0.10, unit: g, source: *nordforsk}
        note: *nordforsk_note
      - id: roll_rms
        location: vessel
        channel: roll
        statistic: rms
        limit: {value: 6.0, unit: deg, source: *nordforsk}
        note: *nordforsk_note

  nordforsk_heavy_manual_work:
    description: Heavy manual work (NORDFORSK 1987 task criteria), everywhere on board.
    source: *nordforsk
    criteria:
      - {id: vertical_acc_rms, location: "*", channel: acc_z, statistic: rms,
         limit: {value: 0.15, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: lateral_acc_rms, location: "*", channel: acc_y, statistic: rms,
         limit: {value: 0.07, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: roll_rms, location: vessel, channel: roll, statistic: rms,
         limit: {value: 4.0, unit: deg, source: *nordforsk}, note: *nordforsk_note}

  nordforsk_intellectual_work:
    description: Intellectual work (NORDFORSK 1987 task criteria), everywhere on board.
    source: *nordforsk
    criteria:
      - {id: vertical_acc_rms, location: "*", channel: acc_z, statistic: rms,
         limit: {value: 0.10, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: lateral_acc_rms, location: "*", channel: acc_y, statistic: rms,
         limit: {value: 0.05, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: roll_rms, location: vessel, channel: roll, statistic: rms,
         limit: {value: 3.0, unit: deg, source: *nordforsk}, note: *nordforsk_note}

  nordforsk_transit_passengers:
    description: Transit passengers (NORDFORSK 1987 task criteria), everywhere on board.
    source: *nordforsk
    criteria:
      - {id: vertical_acc_rms, location: "*", channel: acc_z, statistic: rms,
         limit: {value: 0.05, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: lateral_acc_rms, location: "*", channel: acc_y, statistic: rms,
         limit: {value: 0.04, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: roll_rms, location: vessel, channel: roll, statistic: rms,
         limit: {value: 2.5, unit: deg, source: *nordforsk}, note: *nordforsk_note}

  nordforsk_cruise_liner:
    description: Cruise liner passengers (NORDFORSK 1987 task criteria), everywhere on board.
    source: *nordforsk
    criteria:
      - {id: vertical_acc_rms, location: "*", channel: acc_z, statistic: rms,
         limit: {value: 0.02, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: lateral_acc_rms, location: "*", channel: acc_y, statistic: rms,
         limit: {value: 0.03, unit: g, source: *nordforsk}, note: *nordforsk_note}
      - {id: roll_rms, location: vessel, channel: roll, statistic: rms,
         limit: {value: 2.0, unit: deg, source: *nordforsk}, note: *nordforsk_note}

  # ------------------------------------------------------------------ WTIV paper, Table 10
  # Table 10 reaches us garbled by text extraction (001_d0cec220d5bc6832.txt lines 368-375):
  #   "Description | Ocean Transit | Coastal Transit | DP and Installation"
  #   "Navy Crew | Light Manual Work | Heavy Manual Work | Demanding Work"
  #   "VAcc. 0.275 g | 0.2 g | 0.15 g | MSI 10% *"     "Roll" (no values)     "Pitch 1.5° 1.5°"
  # Reconstruction (docs/criteria.md): four sub-columns under three headers; ocean transit =
  # navy crew, coastal transit = light manual work, DP and installation = heavy manual work and
  # demanding work. The values match NORDFORSK RMS criteria (light 0.20 g, heavy 0.15 g; 0.275 g
  # is NORDFORSK's naval/L<=100 m vertical acceleration at the FP), so they are read as RMS.
  ocean_transit:
    description: Ocean transit, crew comfort (Xiahou et al. 2025 Table 10, "navy crew" column).
    source: &table10 >-
      Xiahou et al. (2025) Investigation on seakeeping of WTIVs considering the effect of
      leg-spudcan well, Appl. Sci. 15, 12701, Table 10 and section 4.2.3
      (reference 001_d0cec220d5bc6832.txt lines 218-219, 368-375)
    criteria:
      - id: vertical_acc_rms
        location: "*"
        channel: acc_z
        statistic: rms
        limit: {value: 0.275, unit: g, source: *table10}
        note: >-
          Table 10 does not say RMS; read as RMS because 0.275 g is NORDFORSK's RMS vertical
          acceleration limit for naval ships (and L <= 100 m merchant ships) at the FP.
      - id: pitch_rms
        location: vessel
        channel: pitch
        statistic: rms
        limit: {value: 1.5, unit: deg, source: *table10}
        note: &pitch_note >-
          The extracted pitch row holds two values "1.5° 1.5°" whose columns are lost; assigned
          to the first two columns (ocean and coastal transit). 1.5 deg RMS is the NATO STANAG
          4154 pitch criterion for naval crew. The roll row is empty in the extraction: no roll
          limit reconstructed.

  coastal_transit:
    description: Coastal transit in the wind farm, loaded (Table 10 "light manual work" column).
    source: *table10
    criteria:
      - {id: vertical_acc_rms, location: "*", channel: acc_z, statistic: rms,
         limit: {value: 0.20, unit: g, source: *table10},
         note: "Equal to the NORDFORSK light-manual-work RMS limit; read as RMS."}
      - {id: pitch_rms, location: vessel, channel: pitch, statistic: rms,
         limit: {value: 1.5, unit: deg, source: *table10}, note: *pitch_note}

  dp_installation:
    description: >-
      DP and installation with construction personnel on board (Table 10 "heavy manual work"
      and "demanding work" columns).
    source: *table10
    criteria:
      - {id: vertical_acc_rms, location: "*", channel: acc_z, statistic: rms,
         limit: {value: 0.15, unit: g, source: *table10},
         note: "Equal to the NORDFORSK heavy-manual-work RMS limit; read as RMS."}
      - id: msi
        location: "*"
        channel: acc_z
        statistic: msi_ohanlon
        limit: {value: 10.0, unit: percent, source: *table10}
        parameters:
          exposure:
            value: 2.0
            unit: h
            source: >-
              project choice: 2 h, the exposure of O'Hanlon & McCauley's experiments (Table
              10 gives no exposure time)
        note: >-
          Table 10 footnote: 10 % MSI "among infrequent travelers of the general public"
          (its reference [27] is not in the extracted text); evaluated with the
          O'Hanlon-McCauley model (McCauley et al. 1976) for unadapted subjects.

  # ------------------------------------------------------------------ motion sickness
  passenger_msi:
    description: Motion sickness of passengers and construction personnel, 2-hour exposure.
    source: *table10
    criteria:
      - id: msi_ohanlon
        location: "*"
        channel: acc_z
        statistic: msi_ohanlon
        limit: {value: 10.0, unit: percent, source: *table10}
        parameters:
          exposure: {value: 2.0, unit: h, source: &exposure_2h "project choice: a 2-h crossing to the wind farm, also the O'Hanlon & McCauley test duration"}
        note: >-
          McCauley et al. (1976) fit of vomiting incidence vs mean |a| (0.798 RMS), frequency
          1/Tz and exposure; the monitor assumes the window's statistics persist over the
          exposure.
      - id: msi_iso
        location: "*"
        channel: acc_z
        statistic: msi_iso
        limit: {value: 10.0, unit: percent, source: *table10}
        parameters:
          exposure: {value: 2.0, unit: h, source: *exposure_2h}
          k_m:
            value: 0.333333333333
            unit: percent/(m/s^1.5)
            source: >-
              ISO 2631-1:1997 Annex D: MSI = K_m MSDV_z, K_m = 1/3 for a mixed population of
              unadapted male and female adults
        note: MSDV_z from the W_f-weighted RMS vertical acceleration (ISO 2631-1 Annex A).

  # ------------------------------------------------------------------ motion-induced interruptions
  deck_work_mii:
    description: Deck work by standing personnel, motion-induced interruptions (tipping).
    source: &stanag >-
      NATO STANAG 4154 (Ed. 3, 2000) Common procedures for seakeeping in the ship design
      process: MII risk limit 1 per minute (also used with the NORDFORSK criteria), as quoted
      in the seakeeping literature; tipping model of Graham (1990) Naval Engineers Journal 102(2)
    criteria:
      - id: mii_lateral
        location: "*"
        channel: acc_y
        statistic: mii_rate
        limit: {value: 1.0, unit: per_min, source: *stanag}
        parameters:
          tipping_ratio:
            value: 0.25
            unit: "1"
            source: >-
              Graham (1990); Graham, Baitis & Meyers (1992) Naval Engineers Journal 104(3):
              lateral tipping coefficient l/h = 0.25 for a standing person (US Navy trials of
              Baitis et al.)
        note: &mii_note >-
          Limit and tipping coefficients are quoted from secondary literature; the primary
          texts were not available here. Graham's one-sided rate (60/Tz) exp(-(l/h g)^2 /
          2 sigma^2); vertical acceleration neglected (include_vertical: false).
      - id: mii_longitudinal
        location: "*"
        channel: acc_x
        statistic: mii_rate
        limit: {value: 1.0, unit: per_min, source: *stanag}
        parameters:
          tipping_ratio:
            value: 0.17
            unit: "1"
            source: >-
              Graham (1990); Graham, Baitis & Meyers (1992): longitudinal (fore-aft) tipping
              coefficient l/h = 0.17 for a standing person
        note: *mii_note

  # ------------------------------------------------------------------ project limits
  dp_jack_down:
    description: >-
      DP jack-down: legs lowered towards the seabed; spudcan touchdown limited by hull roll,
      pitch and the vertical motion of the spudcans.
    source: &project_jack >-
      project choice (docs/criteria.md): the paper's measured significant motions at Hs 1.8 m
      (Xiahou et al. 2025 Table 8, worst heading) scaled linearly to its DP jack-down limit
      Hs 2.5 m (section 4.2.3) and rounded: roll 0.48 deg x 2.5/1.8 = 0.67 -> 0.7 deg, pitch
      0.95 deg x 2.5/1.8 = 1.32 -> 1.3 deg
    criteria:
      - id: roll_significant
        location: vessel
        channel: roll
        statistic: significant
        limit: {value: 0.7, unit: deg, source: *project_jack}
        note: >-
          Leg-seabed impact load scales with max(theta)/T (Xiahou et al. 2025 section 4.2.2,
          after DNV 2015); a significant-amplitude limit keeps the impact statistics of the
          paper's 2.5 m sea state. Linear scaling assumes the same spectral shape.
      - id: pitch_significant
        location: vessel
        channel: pitch
        statistic: significant
        limit: {value: 1.3, unit: deg, source: *project_jack}
      - id: spudcan_heave_significant
        location: "*jacking_guide*"
        channel: disp_z
        statistic: significant
        limit:
          value: 1.0
          unit: m
          source: >-
            project choice: significant vertical motion of the spudcans 1.0 m; the paper's
            CoG heave 0.48 m significant at Hs 1.8 m (Table 8, beam seas) gives 0.67 m at
            Hs 2.5 m, and the jacking guides (20.8 m off the centreline, 35-40 m from the CoG
            longitudinally) add roll and pitch lever arms of the order of 0.25 m and 0.8 m
        note: >-
          The spudcan moves with the leg, vertically below the jacking guide: to first order
          its vertical motion is that of the guide point (the point's disp_z). Check against
          the operability prediction for the wtiv at Hs 2.5 m.
      - id: leg_impact_lateral
        location: vessel
        channel: impact_h
        statistic: max_abs
        limit:
          value: 12.0
          unit: MN
          source: &project_impact >-
            project choice (docs/operations.md): the leg-seabed impact of Xiahou et al. (2025)
            Eq. 17-18 (section 4.2.2) evaluated with the paper's own motions at its DP jack-down
            limit, Hs 2.5 m: Table 8's largest 1/1000th roll, 0.86 deg (90 deg), and pitch, 1.72
            deg (135 deg), at Hs 1.8 m scaled by 2.5/1.8, over the roll period 17.63 s (Table 6,
            CFD full scale) and, for pitch (no period published), Table 3's Tp 8.2 s; with the wtiv
            file's leg stiffnesses and the twin's inertia including added inertia
            (vtwin.dynamics.leg_impact.impact_coefficients), rounded down; docs/validation_operations.md
            prints the forces (section 2). The
            leg's structural capacity is not published: replace with the allowable impact loads of
            the legs when known.
        note: >-
          Design extreme (most probable maximum of the roll rate in 3 h, as 2 pi max(theta/T)) of
          the lateral force on the one spudcan in contact, rigid seabed (DNV 2015 conservative
          assumptions). Applies to vessels with a legs: block; others note the criterion as
          without data.
      - id: leg_impact_vertical
        location: vessel
        channel: impact_v
        statistic: max_abs
        limit: {value: 190.0, unit: MN, source: *project_impact}
        note: Vertical force from pitch (Eq. 18), as leg_impact_lateral.

  deck_wetness:
    description: >-
      Green water: probability that the relative wave elevation reaches a deck edge (watch
      points named deck_edge*), per oscillation (NORDFORSK) and per hour.
    source: &nordforsk_general >-
      NORDFORSK (1987) general operability limiting criteria for ships, as quoted in Faltinsen
      (1990) Sea loads on ships and offshore structures, Table 8.1: probability of deck wetness
      0.05 (per oscillation)
    criteria:
      - id: deck_wetness_per_cycle
        location: "deck_edge*"
        channel: air_gap
        statistic: p_immersion_per_cycle
        limit: {value: 5.0, unit: percent, source: *nordforsk_general}
        note: >-
          Recalled from Faltinsen's Table 8.1, not re-read here (as the NORDFORSK task criteria
          above). The relative elevation is the incident wave, plus the diffracted and radiated
          waves where the vessel has a free-surface database (vtwin.dynamics.relative_motion), minus the deck
          edge's vertical motion.
      - id: deck_wetness_per_hour
        location: "deck_edge*"
        channel: air_gap
        statistic: p_immersion_per_hour
        limit:
          value: 50.0
          unit: percent
          source: >-
            project choice: even odds of green water at a deck edge within an hour; for a
            deck crew this is the point to clear the deck (no published per-hour limit found)

  crane_lifting:
    description: >-
      Crane lifting on DP (the issue's "crane lifting" operation): the persons slinging and
      guiding the load at the crane positions; Table 10's DP-and-installation vertical limit and
      NORDFORSK's heavy-manual-work lateral limit, at the crane points.
    source: *table10
    criteria:
      - {id: vertical_acc_rms, location: "*crane*", channel: acc_z, statistic: rms,
         limit: {value: 0.15, unit: g, source: *table10},
         note: "Table 10 DP and installation (heavy manual work), applied at the crane positions."}
      - {id: lateral_acc_rms, location: "*crane*", channel: acc_y, statistic: rms,
         limit: {value: 0.07, unit: g, source: *nordforsk}, note: *nordforsk_note}
    # The crane's own limits (side lead and off-lead of the load, the dynamic factor of the hook
    # load, the crane's rated sea state) come from its load charts and are not modelled here. The
    # twin's crane points are the boom rests of Table 2; a crane tip point would be added to the
    # vessel file for a lift.

  crane_rest:
    description: >-
      Loaded transit with the crane booms in their rests: vertical acceleration at the boom
      rests (inertia load on rest and sea fastening).
    source: &project_rest >-
      project choice (docs/criteria.md): the paper's significant vertical acceleration at
      the main crane rest P1, 0.361 m/s^2 at Hs 1.8 m (Xiahou et al. 2025 Table 9), scaled
      linearly to its loaded coastal-transit limit Hs 6.0 m (section 4.2.3) gives 1.20 m/s^2
      = 0.123 g; limit 0.125 g
    criteria:
      - id: vertical_acc_significant
        location: "*crane_rest*"
        channel: acc_z
        statistic: significant
        limit: {value: 0.125, unit: g, source: *project_rest}
        note: >-
          Not a structural design value (the boom-rest design accelerations are not
          published); it flags sea states beyond those the paper deems acceptable for loaded
          transit. Replace with the sea-fastening design acceleration when known.

  helideck:
    description: Helicopter landing on the helideck (UK CAA CAP 437 / HCA motion limits).
    source: &cap437 >-
      UK CAA CAP 437 Standards for offshore helicopter landing areas, Ed. 8 (2016, Am. 2
      2021) chapter 6 and the HCA Helideck Limitations List motion limits for large vessels
      (PRH category 1, day): pitch and roll +-3.0 deg, inclination 3.5 deg, significant
      heave rate 1.3 m/s; statistics over the last 20 minutes of the helideck monitoring
      system (HCA HMS standard Rev. 9): maximum pitch, roll and inclination, significant
      heave rate = 2 x RMS heave rate
    criteria:
      - id: roll_max
        location: vessel
        channel: roll
        statistic: max_abs
        limit: {value: 3.0, unit: deg, source: *cap437}
        note: &cap_note >-
          Numbers and their statistics as commonly quoted from CAP 437 Ed. 8 / the HCA HLL;
          the tables themselves could not be read here (only the CAP 437 Ed. 8 Am. 2 HMS
          passage, p. 113). The applicable category and night limits come from the vessel's
          HLL entry. Use the monitor's 20-min window for these limits.
      - {id: pitch_max, location: vessel, channel: pitch, statistic: max_abs,
         limit: {value: 3.0, unit: deg, source: *cap437}, note: *cap_note}
      - {id: inclination_max, location: vessel, channel: inclination, statistic: max_abs,
         limit: {value: 3.5, unit: deg, source: *cap437}, note: *cap_note}
      - id: heave_rate_significant
        location: "*helideck*"
        channel: vel_z
        statistic: significant
        limit: {value: 1.3, unit: m/s, source: *cap437}
        note: *cap_note
