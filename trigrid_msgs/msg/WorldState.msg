# Ground truth after step `step`, in the world frame (robots never see this).
std_msgs/Header header
uint32 step
uint32[] robot_ids
geometry_msgs/Point[] positions
uint8[] stages
bool[] lost
float64[] grid_theta          # each robot's grid heading, world frame
geometry_msgs/Point[] grid_q  # each robot's grid vertex, world frame
float64 theta_spread          # max pairwise heading disagreement (60 degree aware), radians
float64 q_spread              # max pairwise grid disagreement, metres
uint32[] first_visits         # per robot: vertices of T^ it was first to visit
float64[] path_lengths        # per robot: metres travelled so far
string[] events               # what happened at this step (a robot lost, rejoined, ...)
uint32 vertices               # |T^| once known, else 0
uint32 visited                # visited vertices of T^
float64 coverage              # visited / vertices, 0 until known
geometry_msgs/Point[] targets # target search: the hidden targets, world frame
int64[] target_found_step     # per target: the step it was found, -1 not yet
uint32[] target_found_by      # per target: the robot that found it, 0 not yet
