# One robot-to-robot message, re-expressed for its receiver (Remark 3.1).
uint32 sender
uint32 receiver
uint32 seq            # sender's step when it was sent
int64 ack             # seq of the last message the sender received from the receiver, -1 none
uint8 stage           # sender's stage: 1 consensus, 2 search
uint32 grid_origin    # stage 2: (id << 20) | step of the robot that fixed the sender's grid; 0 in stage 1
float64 theta         # sender's theta in the sender->receiver frame
geometry_msgs/Point q # sender's q in the sender->receiver frame; the labels below are this grid's
MapFragment map       # what the receiver may lack, not the whole map
bool has_target       # the sender declares the vertex it is heading for (stage 2) ...
int32 target_a        # ... at this label
int32 target_b
ValueFragment visits  # patrol policies that share last visits: those the receiver may lack
ValueFragment edges   # policies that share edges: visited vertices' masks of neighbours
                      # not reachable along a free edge + 1 (bit i: label offset
                      # (1,0), (0,1), (-1,1), (-1,0), (0,-1), (1,-1))
ValueFragment finds   # target search: found targets the receiver may lack (value 1)
