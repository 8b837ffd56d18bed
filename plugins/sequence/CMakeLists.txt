# The `sequence` player: a recorded depth + pose sequence into a schedule (`kestrel replay`).
kestrel_plugin(kestrel_sequence_plugin SOURCES sequence_player.cpp
               DEPS kestrel_messages kestrel_sequence)
kestrel_embed_text(kestrel_sequence_plugin ${CMAKE_CURRENT_SOURCE_DIR}/sequence.yaml kestrel_sequence_yaml)
