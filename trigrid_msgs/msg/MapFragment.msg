# Map states a receiver may lack, not the whole map. Vertex i is the label (a[i], b[i]) of the
# grid its RadioMessage carries: q + a r n1 + b r n2, n1 = (cos theta, sin theta),
# n2 = (cos(theta + 60 deg), sin(theta + 60 deg)), with theta and q in the sender->receiver
# frame (Remark 3.1): integers relative to a relative grid, so no frame is shared.
# States only grow: BLOCKED < OPEN < VISITED, so merging is a per-vertex maximum.
uint8 BLOCKED=1
uint8 OPEN=2
uint8 VISITED=3
int32[] a
int32[] b
uint8[] state
