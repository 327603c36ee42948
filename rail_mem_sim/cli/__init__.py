"""Console entry points without ROS: ``rail-mem-study``, ``rail-mem-analyze``,
``rail-mem-pipeline`` (which starts the nodes as processes)."""
