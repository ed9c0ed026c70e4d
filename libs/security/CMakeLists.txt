# The keystore: OpenSSL keys, certificates and S/MIME signatures, and the folder layout every
# service reads its identity from (DDS Security, gRPC TLS). No middleware here.
find_package(OpenSSL REQUIRED)
couav_add_library(security
  SOURCES src/pki.cpp src/keystore.cpp
  PUBLIC_DEPS couav::util
  PRIVATE_DEPS OpenSSL::Crypto)
