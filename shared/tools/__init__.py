"""The tools: the launcher, the monitor, process graphs, the Foxglove views and layout."""
