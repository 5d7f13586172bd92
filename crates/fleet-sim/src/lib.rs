//! Multi-AGV factory simulation over any global and local planner: tasks, metrics, traces
