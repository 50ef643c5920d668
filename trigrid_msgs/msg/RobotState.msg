# A robot's own account of itself after step `step`, for the recording and the world's bookkeeping.
uint8 READY=0
uint8 CONSENSUS=1
uint8 SEARCH=2
uint32 step
uint32 robot_id
uint8 stage
uint32 grid_origin            # stage 2: id of the robot that fixed this grid; 0 in stage 1
bool stopped                  # stop rule (5): the robot knows of no unvisited vertex
Grid grid                     # own frame
geometry_msgs/Point position  # own frame
uint32 known_vertices
uint32 visited_vertices
uint32 open_vertices
string policy                 # the stage-2 policy this robot runs (all robots of a run agree)
uint32 targets_known          # target search: found targets this robot knows of
