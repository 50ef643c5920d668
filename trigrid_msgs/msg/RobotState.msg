# A robot's decision and its own account of itself at step `step`: the world moves it to
# `position` and senses `grid` next; the rest is for the recording and the world's bookkeeping.
uint8 READY=0
uint8 CONSENSUS=1
uint8 SEARCH=2
uint32 step
uint32 robot_id
uint8 stage
uint32 grid_origin            # stage 2: (id << 20) | step of the robot that fixed this grid; 0 in stage 1
bool stopped                  # stop rule (5): the robot knows of no unvisited vertex
Grid grid                     # own frame: the grid whose vertices the world reports next step
geometry_msgs/Point position  # own frame: where the robot goes (its current position to stay)
uint32 known_vertices
uint32 visited_vertices
uint32 open_vertices
string policy                 # the stage-2 policy this robot runs (all robots of a run agree)
uint32 targets_known          # target search: found targets this robot knows of
