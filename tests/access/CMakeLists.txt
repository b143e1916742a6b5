# Access control without a socket: the named token table (--token-file) and the audit log.
slabcast_add_gtest(TokenTableTest SOURCES TokenTableTest.cpp
  LIBS slabcast::access LABELS unit TIMEOUT 60)
slabcast_add_gtest(AuditLogTest SOURCES AuditLogTest.cpp
  LIBS slabcast::access LABELS unit TIMEOUT 60)
