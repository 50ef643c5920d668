"""trigrid world: the pure world model, the world node, the recorder and the launcher."""
