name: corridors
# an L-shaped hall whose two wings are joined by a doorway, with pillars
boundary: [[0,0],[18,0],[18,6],[8,6],[8,14],[0,14]]
obstacles:
  - [[0,6.6],[3,6.6],[3,7.4],[0,7.4]]
  - [[5,6.6],[8,6.6],[8,7.4],[5,7.4]]
  - [[11,2],[12,2],[12,3],[11,3]]
  - [[14.5,3],[15.5,3],[15.5,4],[14.5,4]]
  - [[3,10],[5,10],[5,11],[3,11]]
grid: {side: 1.0}
robots: {sensing_range: 1.0, comm_range: 2.0}
