# Build-time fix-up of fastddsgen 2.3's output (the generated code itself is never committed):
# every constructor of a generated type calls registermodeshaper_busTypes(), which re-adds all
# the TypeObjects to Fast DDS' TypeObjectFactory each time (string-keyed map look-ups and
# TypeIdentifier comparisons under its mutex): 12 us per constructed sample on this machine,
# paid for every request written and every status / result published or received. Newer
# fastddsgen releases register once (std::call_once); this does the same. The registration
# stays as generated, it only runs once per process (idempotent anyway).
# Usage: cmake -DFILE=<generated modeshaper_busTypeObject.cxx> -P register_once.cmake
file(READ "${FILE}" text)
set(signature "void registermodeshaper_busTypes()\n{")
string(FIND "${text}" "${signature}" at)
if(at EQUAL -1)
  message(FATAL_ERROR "register_once.cmake: '${signature}' not found in ${FILE} (fastddsgen output changed?)")
endif()
string(REPLACE "${signature}"
  "static void registermodeshaper_busTypes_once();\nvoid registermodeshaper_busTypes()\n{\n    static std::once_flag once;\n    std::call_once(once, registermodeshaper_busTypes_once);\n}\n\nstatic void registermodeshaper_busTypes_once()\n{"
  text "${text}")
file(WRITE "${FILE}" "#include <mutex>\n${text}")
