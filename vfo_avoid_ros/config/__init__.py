"""The configuration room: every parameter declared once, and the parameter files.

``schema`` declares a dataclass field with its ROS descriptor metadata and checks values;
``params`` the law's parameters (controller, reference and scenario, law choice),
``drive`` the plant's, ``nodes`` each node's own and the node -> dataclasses table,
``topics`` the topic table, ``experiment`` the Experiment they make up, and
``params_file`` reads and writes ``--params-file`` YAML as Experiments. The bottom room:
it imports nothing of the package and nothing of ROS, so the law, the plant, the
evaluation and the nodes all read the same declarations.
"""
