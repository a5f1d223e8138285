# Wire protocol: CRC-32, COBS, codec round trips, docs/protocol.md's hex vectors, corruption.
gapless_add_test(test_protocol SOURCES test_crc_cobs.cpp test_wire.cpp LIBS core)
