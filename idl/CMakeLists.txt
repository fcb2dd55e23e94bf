# Bus message definitions (DDS IDL via idlc_generate, LCM via lcm-gen) are compiled here at build
# time. The bus lands with the daemon (issue 5); until then this folder only checks that the code
# generators the build will need are installed.
find_program(SPLATMAP_LCM_GEN lcm-gen REQUIRED)
find_program(SPLATMAP_IDLC idlc REQUIRED)
