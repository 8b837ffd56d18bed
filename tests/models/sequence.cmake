# Recorded sequences for `kestrel replay` (models/sequence): readers, association, bad input;
# the PNG reader against OpenCV's.
kestrel_test(sequence_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/sequence_test.cpp
             DEPS kestrel_sequence kestrel_opencv_imgcodecs)
