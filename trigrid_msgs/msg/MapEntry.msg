# One map vertex a receiver may lack, at its position in the sender->receiver frame
# (origin at the receiver, x axis along the line from sender to receiver, Remark 3.1).
# States only grow: BLOCKED < OPEN < VISITED, so merging is a per-vertex maximum.
uint8 BLOCKED=1
uint8 OPEN=2
uint8 VISITED=3
float64 x
float64 y
uint8 state
