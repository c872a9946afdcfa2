"""The benchmarks: numbers with goals, stamped with their provenance, never pass/fail tests.

Run every module from the repository root, with the venv's Python
(``.venv/bin/python -m benchmarks.<module>``); each imports only the installed package
(``vfo_avoid_ros``) and its own modules.

- ``run``: every benchmark below, each in its own process; merges them into results.json.
- ``core``: one control step with 1 and 10,000 obstacles, the offline simulator's speed.
- ``ros`` (a package): the ROS 2 nodes as processes: pose-to-command latency, the loop
  under input load, control period jitter, CPU per node, recorder losses, lockstep speed,
  the controller fuzzer.
- ``montecarlo``, ``noise``, ``beyond``, ``controllers``, ``campaign``, ``experiments``:
  the campaigns, the camera-noise options, delay compensation and the sampled-data
  options, the controllers compared, campaign throughput, the paper's five experiments.
- ``moving``: moving obstacles, the law with velocities against static lists, and the
  figure of a crossing run.
- ``robot``: on the generic diff-drive plant, the options beyond the paper at 0, 2 and
  5 mm of odometry noise, and the noisy Monte-Carlo with config/robot.yaml's options.
- ``fuzz``: the controller fuzzer (hypothesis), shared with test/nodes/test_fuzz_controller.py.
- ``nodes``: helper processes the ROS benchmarks start (echo node, load node, tick floor,
  tuned controller).
- ``tables``: the docs' result tables, generated from the result files.
- ``stamped``: where the results live (benchmarks/results/, earlier snapshots in
  benchmarks/results/before/) and how they are read and written.
- ``scenes``: the obstacle loads.
"""
