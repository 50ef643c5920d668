# A robot's decision for step `step`: where to go and which grid to sense next.
uint32 step
uint32 robot_id
geometry_msgs/Point target   # own frame; equal to the current position to stay
Grid grid                    # the grid whose vertices the world reports at the next step
