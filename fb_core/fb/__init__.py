"""Forward-Backward representations: batched ("parallel") layers, networks, losses, agent
update and replay buffer. Knows nothing about files or experiments."""
