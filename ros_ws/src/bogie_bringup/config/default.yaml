# The default scenario of `bogie run`: the Table 8.2 Class 5M vehicle at 80 km/h on a random
# FRA class 4 track for 30 s of travel, simulated live (paced to wall-clock time), through stress and
# fatigue; the suspension and contact forces, the fatigue state and /diagnostics recorded in
# full to bags/ (28 GB per 24 h, README "What is recorded"; the stresses are not
# recorded: a replay or `bogie life` of the recorded forces recomputes them exactly), split
# every 256 MiB, the oldest files deleted above 32 GiB.
# A standard ROS 2 parameter file: the same file serves `bogie run --config` (one process),
# each node's entry point (`stress_node --ros-args --params-file default.yaml`) and the launch
# files. Sections are keyed /**/<node name>: they apply to the node in any namespace.
# One clock per run (docs/conventions.md, "Time"): the dynamics node publishes the simulated
# time on /clock and every node stamps its messages with it.
/**:
  ros__parameters:
    use_sim_time: true
/**/dynamics_node:
  ros__parameters:
    config_file: ""                 # "" = thesis Table 8.2 vehicle and track
    speed_m_s: 22.2222222222        # 80 km/h
    irregularities: "[{type: random, spectrum: fra4, seed: 4}]"
    bogie: leading
    block_size: 1000                # samples per message (0.1 s at dt = 1e-4 s)
    pacing: wall_clock              # live, as on the train; as_fast_as_possible for batch runs
    publish_clock: true             # simulated time on /clock (use_sim_time above)
    duration_s: 30.0                # <= 0: unlimited
/**/stress_node:
  ros__parameters:
    # "builtin": the built-in frame model (bogie fe build, cached under build/fe) with the
    # hotspots chosen by `bogie run` (top 50 by unit-load von Mises, away from the seats).
    table_path: builtin
    measure: signed_von_mises
/**/fatigue_node:
  ros__parameters:
    material:
      sut_pa: 490.0e6               # Table 8.1
      sy_pa: 260.0e6
    sn:
      curve: shigley
      reliability: 0.99             # thesis Sec. 8.1
    mean_stress:
      model: goodman
      compressive: zero
    damage:
      critical: 1.0
    checkpoint:
      path: ""                      # e.g. /var/lib/bogie/fatigue.ckpt on the train
    publish_rate_hz: 2.0
/**/recorder_node:
  ros__parameters:
    output_dir: bags
    bag_name: ""                    # "" = bogie_<UTC date-time>
    pattern: ".*/bogie/(forces|contact_forces|fatigue_state)"   # /bogie/... and /<ns>/bogie/...
    topics: ["/diagnostics"]
    split_size_bytes: 268435456     # 256 MiB per file (bounds the recorder's memory, see README)
    max_total_bytes: 34359738368    # 32 GiB for all bags in output_dir; oldest closed files go first
