# A triangular grid T[q, theta] in the sender's own frame (paper, Sec. 3).
# theta: heading of one of the three grid line families, radians (60 degree symmetric).
# q: one vertex of the grid.
float64 theta
geometry_msgs/Point q
