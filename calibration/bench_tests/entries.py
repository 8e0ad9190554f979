"""The bench tests calibration knows, one entry a rig (the fields: entry.py). A new rig
is its file in rigs/, an entry here and its tests.

Where the measured numbers come from:
- lab noise: what a bench's instrument reads to (a ruler, a protractor, a scale, a stopwatch, a video frame);
- condition spans: what a lab can plausibly set (mm, deg, deg/s, g);
- runs for a tenth of a box (``Information``): bench/bench_heap_information.py and bench/bench_bed_scatter.py
  (2026-12-17/18), bench/bench_bean_bean_tests.py for the sled (2026-12-24) and the bed roll (2026-12-25), one
  parameter at a time across the box, 10-20 runs an end; docs/bean-bean-information.md). The heap's and silo's: the default 12-sphere bean at full scale (1000-bean heaps,
  the bench's protocol), the calibrated bean-steel values, a 2^3 factorial over the paper's ascent box (two
  corners, low static and high rolling friction, are not representable in PyBullet with that steel) and two
  centre runs; 2 (10 x 1.96 x run sd / effect)^2 where the effect across the box was resolved (more than 2 se).
  With 4 degrees of freedom behind each run sd these are good to a factor of ~2, enough to rank; the silo's,
  from 6 discharges (2 degrees of freedom: two points unrepresentable, two jammed), to a factor of ~3;
- CPU seconds a run: medians of the same benchmarks on a quiet core.
"""
from __future__ import annotations

from calibration.bench_tests.entry import BenchTest, Information

# Drops from 20 mm: there a reading offset is most of the rebound, and with a 20 mm drop in the set diagnose named
# a +8 mm offset in 10 of 10 labs and a speed-dependent restitution in 8 of 10, where 50-700 mm could not tell them
# apart (docs/diagnosis-rates.md).
DROP = BenchTest(
    rig="drop", lab_noise={"rebound_mm": 0.10},
    condition_spans={"drop_height_mm": (20.0, 1000.0)},
    diagnosed_parameter="bean_steel.restitution",
    diagnosed_because="a bean dropped on steel rebounds as its bean-steel restitution lets it (the paper's free fall)")

# Weights on a slide's carrier up to 300 g (60 times a 5 g slider's own weight) separate a load-dependent friction
# from cohesion.
SLIDE = BenchTest(
    rig="slide", lab_noise={"slide_angle_deg": 0.5},
    condition_spans={"tilt_rate_deg_s": (0.5, 5.0), "added_load_g": (0.0, 300.0)},
    diagnosed_parameter="bean_steel.static_friction",
    diagnosed_because="a bean slides on a tilting steel plate at the angle its bean-steel static friction sets")

ROLL = BenchTest(
    rig="roll", lab_noise={"roll_distance_mm": 0.05},
    condition_spans={"release_mm": (20.0, 200.0), "incline_deg": (15.0, 45.0)},
    diagnosed_parameter="bean_steel.rolling_friction",
    diagnosed_because="a bean rolled off a steel incline onto steel stops where its bean-steel rolling friction "
                      "has taken its energy")

REPOSE = BenchTest(
    rig="repose",
    # The heap's other readings: a ruler (+-0.5 mm on ~40 mm), a scale and a ruler for the bulk density, a video of
    # the lift (a frame at 25 fps is 0.8 mm of lift at 20 mm/s, on ~30 mm), the profile's angles as the angle's; a
    # count of beans off the plate is exact.
    lab_noise={"repose_deg": 0.5, "heap_height_mm": 0.02, "heap_radius_mm": 0.02, "beans_off_floor": 0.0,
               "bulk_density_kg_m3": 0.01, "repose_lower_deg": 0.5, "repose_upper_deg": 0.5,
               "lift_half_out_mm": 0.03, "lift_90_out_mm": 0.03},
    not_diagnosed="a heap gives one angle per 5.5-minute run with a scatter as large as its response across the box, "
                  "and emulators per condition need hundreds of runs; calibrate the bean-bean set with "
                  "`beancal calibrate bean --method waves` and compare the heap with `beancal compare`",
    waves_runs_per_point=1,   # the costly run: one a design point
    cpu_s_a_run=360,          # a quiet core's; on a shared machine a heap took 813 s (2026-12-18)
    information={
        # The 2026-12-18 run. An earlier run of the same design and seeds (2026-12-17, on the machine this one
        # replaced) drew other heaps and needed 2-4x fewer; why was not checked. These, the larger, are kept.
        "bulk_density_kg_m3": Information(
            {"bean_bean.restitution": 40, "bean_bean.static_friction": 31, "bean_bean.rolling_friction": 123},
            "the poured bulk density in the tube before the lift (the same heap runs)"),
        "lift_90_out_mm": Information(
            {"bean_bean.static_friction": 23, "bean_bean.rolling_friction": 68},
            "the lift at which 90 % of the beans are out of the tube (a video of the same runs)"),
        "lift_half_out_mm": Information(
            {"bean_bean.static_friction": 39, "bean_bean.rolling_friction": 170},
            "the lift at which half of the beans are out of the tube"),
        "heap_height_mm": Information(
            {"bean_bean.static_friction": 70, "bean_bean.rolling_friction": 77},
            "the heap's height (a ruler on the same heaps)"),
        "heap_radius_mm": Information({"bean_bean.static_friction": 60},
                                      "the heap's base radius (a ruler on the same heaps)"),
        "repose_upper_deg": Information({"bean_bean.rolling_friction": 76},
                                        "the angle of the heap's upper half (the same photos)"),
        # The angle itself: rolling friction barely resolved in this run (2.3 se), none in the earlier one.
        "repose_deg": Information({"bean_bean.rolling_friction": 158}, "the angle of repose itself (more heaps)"),
    })

# An aimed bed drop (~1 s a run) scatters ~15 % from one run to the next (where on a bed bean the impact falls; a
# hand-released one 63 %: it took 8 a point): 8 runs a waves point (4 until 2026-12-24: the bed roll, which
# restitution moves too, needs it pinned tighter; a heap's point costs 40 times these 8).
BED_DROP = BenchTest(
    rig="bed_drop", lab_noise={"rebound_mm": 0.10},
    condition_spans={"drop_height_mm": (50.0, 1000.0)},
    diagnosed_parameter="bean_bean.restitution",
    diagnosed_because="an aimed drop onto glued beans rebounds as the bean-bean restitution lets it, and nothing "
                      "else of the box moves it (docs/bean-bean-information.md)",
    waves_runs_per_point=8, cpu_s_a_run=2,
    # The factorial at 4 drops a point (28 dof); bench_bed_scatter's 11 agrees.
    information={"rebound_mm": Information({"bean_bean.restitution": 9}, "an aimed drop on a bean bed (rig bed_drop; docs/bench-protocols.md)")})

# The rig's default sled (three beans end to end along the slope, confirmed over 5 mm, 10 deg/s), ~1 s a run. Its
# onset scatters 5.5 deg pooled over lab 1's 23 waves points (sd 2.3-7.4 a point, a long right tail: a sled that
# catches on the bed stands to 50-68 deg where the median is 44), not the 2.7 deg that 10 runs at each of 7 points
# had measured; with 10 runs a point static friction kept 58 % of its box (the projection at 5.5 deg: 65 %). 30 runs
# a point and 80 at the lab project 41 % (bench/waves_projection.py), for ~0.3 of a heap's CPU a point.
BED_SLIDE = BenchTest(
    rig="bed_slide", lab_noise={"slide_angle_deg": 0.5},
    # Tilt speeds from 2 deg/s: a sled tilted at 0.5 deg/s runs ~87 s simulated (~18 s of a core, against ~2.6 s at
    # 10 deg/s), and the recommendations' 61 such runs were 42 % of a 7-condition bed set's CPU from an empty cache
    # (docs/diagnosis-rates.md, 2026-12-25); the onset scatters alike at 2 and 10 deg/s (rigs/bed_slide.py).
    condition_spans={"tilt_rate_deg_s": (2.0, 10.0)},
    diagnosed_parameter="bean_bean.static_friction",
    diagnosed_because="a sled of glued beans that cannot roll starts down a bed of beans at the angle the bean-bean "
                      "static friction sets, with nothing from rolling friction or restitution",
    waves_runs_per_point=30, cpu_s_a_run=1.2,
    # Response +13.8 deg across static friction's box (bench/bench_bean_bean_tests.py, 2026-12-24, 10 runs at the
    # ascent box's centre and at each parameter's ends) against the 5.5 deg run sd the waves measured on lab 1.
    information={"slide_angle_deg": Information(
        {"bean_bean.static_friction": 122},
        "the onset of a sled of three glued beans on a bed of beans (rig bed_slide; docs/bench-protocols.md)")})

# The silo's flow rate and retained beans respond most to bean-bean rolling friction across the ascent box (flow
# rate -0.122 log against -0.068 for static friction and +0.016 for restitution, retained beans +45 against +15
# and +18; docs/bean-bean-information.md). Its readings: a scale read against time (flow rate, 2 %), a stopwatch
# (3 %), a count of what is left. A discharge costs about 0.8 of a heap's CPU (on the shared machine of
# 2026-12-18 a heap took 813 s and a discharge 660 s): one run a waves point.
HOPPER = BenchTest(
    rig="hopper",
    lab_noise={"flow_rate_g_s": 0.02, "discharge_time_s": 0.03, "beans_retained": 0.0, "bulk_density_kg_m3": 0.01},
    diagnosed_parameter="bean_bean.rolling_friction",
    diagnosed_because="of the three bean-bean parameters rolling friction moves the silo's flow rate and the beans "
                      "it keeps most across the ascent box (docs/bean-bean-information.md)",
    waves_runs_per_point=1, cpu_s_a_run=290,
    information={  # rigs/hopper.py defaults: 1500 beans, a 36 mm orifice in a 90 mm flat-bottomed silo
        "flow_rate_g_s": Information({"bean_bean.static_friction": 177, "bean_bean.rolling_friction": 55},
                                     "the silo's mass flow rate (rig hopper)"),
        "discharge_time_s": Information({"bean_bean.restitution": 26, "bean_bean.static_friction": 72},
                                        "the silo's discharge time (rig hopper)"),
        "beans_retained": Information({"bean_bean.rolling_friction": 91},
                                      "the beans left on the silo's flat bottom (rig hopper)"),
        "bulk_density_kg_m3": Information({"bean_bean.restitution": 85, "bean_bean.static_friction": 31},
                                          "the bulk density poured into the silo (rig hopper)"),
    })

# A bean rolled down a 35 deg bed of glued beans, timed over its first 30 mm on a video (~0.19 s; a frame at 240 fps
# is ~2 %): the one bean-bean reading that moves with rolling friction many times more than with restitution or
# static friction (docs/bean-bean-information.md); ~0.4 s a run, scatter ~1.3 % from the bed and the release: 10 runs
# a waves point (a heap's point costs 840 times one, 80 times its 10). Over 40 mm (2026-12-25, a day) it was rough in
# restitution (rigs/bed_roll.py); over 150 mm (until 2026-12-25) it scattered ~5 % and beans stopped short of the mark.
BED_ROLL = BenchTest(
    rig="bed_roll", lab_noise={"roll_time_s": 0.022},
    condition_spans={"incline_deg": (30.0, 50.0), "run_mm": (30.0, 90.0)},
    diagnosed_parameter="bean_bean.rolling_friction",
    diagnosed_because="a bean's time over its first 30 mm down a bed of beans moves with the bean-bean rolling "
                      "friction three times as much as with static friction and not with restitution",
    waves_runs_per_point=10, cpu_s_a_run=0.38,
    # bench/bench_bean_bean_tests.py, 2026-12-25, 20 runs a point ("bed_roll 35 deg, 30 mm"). Static friction moves it
    # too (the start's slip); restitution does not resolve.
    information={"roll_time_s": Information(
        {"bean_bean.rolling_friction": 14, "bean_bean.static_friction": 135},
        "the time a bean takes to roll 30 mm down a 35 deg bed of glued beans (rig bed_roll; "
        "docs/bench-protocols.md)")})

# The order is the order of every listing (diagnose's rigs, the waves' tests, the information table).
ENTRIES = (DROP, SLIDE, ROLL, REPOSE, HOPPER, BED_DROP, BED_SLIDE, BED_ROLL)
