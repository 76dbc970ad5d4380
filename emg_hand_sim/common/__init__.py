"""The shared layer of every node and command: parameters, QoS profiles, discovery,
rate-limited warnings, paths to the package's files, stamps, the node runner."""
