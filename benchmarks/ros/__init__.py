"""Benchmarks of the ROS 2 nodes: latency floor, loop under load, jitter, CPU, recording.

A node under test runs as its own process, started as ``ros2 run`` would start it
(``python -m vfo_avoid_ros.nodes.<node> --ros-args --params-file P -r __ns:=/<unique>``,
P being config/experiment1.yaml keyed by the namespaced node names: rcl matches a plain
``vfo_controller:`` key only in the root namespace), on a DDS domain of its own with
ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST. The probe that publishes poses and times the
answers is a node in this process (time.perf_counter at publish and in the receiving
callback). A command is *fresh* when its controller_state row (paired with it by DDS
source timestamps: a step publishes its command, then its row) has stopped == 0; the
rates, gaps and jitters count fresh commands only.

Parts (``--parts``, all by default):

latency   pose-to-command latency, ``--samples`` poses (800) after 1 s of warm-up, for
          benchmarks.nodes.echo (a bare rclpy node: pose in, Float64MultiArray out:
          the floor; with the controller's default realtime_priority) and the controller
          with trigger 'pose' (the two take turns, 16 rounds of a sixteenth of the poses
          each, pooled) and trigger 'timer', each
          with 1 and ``--obstacles`` (10,000: plant.random_scenes.obstacle_field, a dense
          A1/A3 field round the path) obstacles, latched. The poses are sent every
          (1 + 1/samples)/45 s, so that their phase against a 45 Hz timer sweeps one
          whole period: the 'timer' latency includes the wait for the next tick.
load      the measured problem: the controller (each trigger), poses at 45 Hz for
          ``--seconds`` (10) from the probe, a latched Path, the obstacles republished at
          ``--republish-hz`` (10) by benchmarks.nodes.load (another process), which also
          listens to obstacle_markers: rate of fresh commands, largest gap, jitter p99
          (|inter-arrival - 1/45|), fraction of non-zero commands, latency.
contention the load part's problem (``--seconds`` of 45 Hz poses, ``--obstacles`` republished)
          beside benchmarks.nodes.contention at normal priority: two CPU-bound processes,
          a short Python process (numpy and matplotlib start-up, a figure written) every
          0.5 s, a node joining the graph every 3 s for 1.5 s (commands, /diagnostics,
          the latched markers), or issue 25's mixed load instead (a loop of ``vfo_avoid
          experiment`` on another domain id, a loop of ``vfo_avoid simulate``, the nodes
          joining); beside each, the echo node (the floor under the same contention) and
          both triggers (with ``--obstacles``, and 100 beside the busy processes), with
          the default realtime_priority and under normal scheduling, every participant
          on UDPv4 (the launch files' default) and the probe under SCHED_FIFO; then the
          realtime rows on Fast DDS's shared memory for comparison: largest gap between fresh
          commands at the subscriber and at the controller (their source timestamps),
          the probe's own largest pause in sending poses, and from the controller's
          /diagnostics the stale poses dropped, the minute's largest gap and the
          arrival-to-in-force time of the Path and the obstacle list, with where it went
          (issue 25).
jitter    three times ``--jitter-seconds`` (60) of the scenario, controller (trigger
          'timer'), drive emulator (system clock) and recorder processes, plus load_node
          (the obstacles at 10 Hz, a markers listener): control period jitter p99
          (|period - 1/45|) at the controller (source timestamps of its fresh commands,
          pooled over the three runs; each run's own too) and at a listener, and the
          CPU share of every process (with its live descendants: the controller's input
          process is counted as the controller's). With the controller's default
          realtime_priority (50: SCHED_FIFO) and under normal scheduling
          (realtime_priority 0), taking turns; beside the controller
          benchmarks.nodes.tick_floor, a bare loop sleeping to the same ticks with the same
          scheduling: the floor that the machine alone leaves.
cpu       the same graph at experiment 1's rates (45 Hz control and vision, 512 Hz drive
          loops, recorder) with its 1 obstacle for ``--seconds``, trigger 'pose' (the
          default, which experiment 1 runs) and 'timer': CPU share of each process
          (/proc/<pid>/stat utime + stime over the window / wall time; 1.0 = one core).
recorder  a recorder process at 5x experiment 1's message rate (1125 msg/s) for 10 s,
          then SIGINT: messages sent minus messages in the bag.
lockstep  30 s of experiment 1 / wall time of nodes.graph.run_lockstep (no recorder).
fuzz      benchmarks.fuzz run as its own process (``--fuzz-inputs``, 10,000).

The obstacles are republished two ways (load and jitter): the same list each time, which
the controller drops after a compare, and, key suffix ``_varied``, a new list each time
(load_node ``--vary``: the table shifted by a different 0.1 mm step, as a perception
node's output changes from frame to frame), which it parses, checks and draws every time
(latest wins).

Experiment, off by default: ``--tuned-controller`` (benchmarks.nodes.tuned_controller: the
package's node with the GC frozen after start-up and a 0.5 ms GIL switch interval, the
change proposed for it).

benchmarks/results/ros.json (``--out``): ``latency``, ``load``, ``jitter``, ``cpu`` (one entry per
run, keyed <target>_<obstacles>_obstacles; each with its ``stream`` of commands and, for
the graph runs, ``cpu_share``), ``obstacle_field`` (the large load and its A1/A3 checks),
the flat keys of fuzz (fuzz_*), recorder (recorder_*) and lockstep (lockstep_*),
``goals`` (a list, what benchmarks.tables puts in docs/robustness.md: name, what, measured,
goal, met (the computed pass flag; None: not measured), derived (this script's reading
of "never late", not an issue's number)), ``controller_variant``,
``part_wall_s`` and ``provenance``.

Run: python -m benchmarks.ros [--parts latency,load,contention,...] [--seconds 10]
     [--jitter-seconds 60] [--samples 800] [--obstacles 10000] [--republish-hz 10]
     [--fuzz-inputs 10000] [--tuned-controller]
     [--out benchmarks/results/ros.json]; benchmarks.run runs it with the others.

The modules: ``experiment`` (experiment 1, its rates and obstacle loads), ``processes``
(node and helper processes, their CPU time), ``streams`` (what the probe receives:
commands, latency, rate, jitter), ``probe`` (one node process against the probe),
``graph`` (the whole graph as processes), ``parts`` (each part), ``goals`` (the goals and
their verdicts) and ``__main__`` (the command).
"""
