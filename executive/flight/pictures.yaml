# The flight pictures (executive/flight/pictures.hpp): topdown.png, side.png and
# `kestrel verify --plot`. Not from the paper: how the pictures are drawn.
# side view: only the parts of obstacles within this horizontal distance of the flown path
# (a body of 0.1 m radius passing 1 m from a trunk is well clear of it)
side_corridor_half_width_m: 1.0
inset_span_m: 4.0          # the width of ground (and height, side view) an inset shows
inset_size_px: 260         # an inset's side
max_insets: 6              # the closest approach plus the first contacts (the rest are counted)
image_long_side_px: 1400   # a view's plot, its longer side
max_px_per_m: 40.0         # a view's plot scale at most (short flights)
