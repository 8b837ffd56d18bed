# vicon_room.yaml with the desk where EuRoC V1_02 begins (0.515, 1.997, 0.971): the track
# starts inside it, which only a frame mismatch explains.
name: vicon_room_desk_at_start
bounds: {min: [-5, -5, -1], max: [5, 5, 4]}
obstacles:
  - {type: box, center: [0.5, 2.0, 0.9], size: [1.2, 1.2, 1.0], name: desk}
