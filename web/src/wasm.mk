# The WebAssembly build of meshbits (scripts/build_wasm.sh runs this; docs/web.md "WebAssembly").
# Inputs: the C API (src/capi, without its CGAL TU), the header-only core and AO record, and what
# the fracture record and cutter builders need from src/fracture (no copyleft/, no JSON, no IO).
# Objects and dependency files go to $(OBJ); the module to $(DIST). Variables from the script:
# ROOT (source root), OBJ, DIST, EMCC, EMXX, EXPORTS.
ROOT ?= .
OBJ ?= $(ROOT)/build/wasm
DIST ?= $(ROOT)/web/dist

CAPI_SRC := $(filter-out %_cgal.cpp,$(wildcard $(ROOT)/src/capi/*.cpp))
FRACTURE_SRC := $(addprefix $(ROOT)/src/fracture/,noise.cpp recipe.cpp fracture_record.cpp \
  fracture_recipe.cpp cutter_mesh.cpp proper_pairs.cpp marching_cubes.cpp solid_check.cpp fragments.cpp \
  repair_solid.cpp encode_fracture.cpp fragment_attributes.cpp)
SRC := $(CAPI_SRC) $(FRACTURE_SRC)
OBJS := $(patsubst $(ROOT)/%.cpp,$(OBJ)/%.o,$(SRC)) $(OBJ)/web/src/wasm_layout.o

# -fwasm-exceptions: the C API turns exceptions (std::bad_alloc) into statuses; native wasm
# exception handling costs nothing on the paths that do not throw (Node >= 17, Chrome >= 95).
# web/src/compat first: stand-ins for what Emscripten 3.1.6 lacks (compat/README.md). GLM only
# (header-only, SYSTEM) from a folder of its own: /usr/include itself must not be searched.
CXXFLAGS := -std=c++20 -O3 -fwasm-exceptions -DNDEBUG -Wall -Wextra -Wshadow \
  -I$(ROOT)/web/src/compat -include $(ROOT)/web/src/compat/charconv_float.hpp \
  -I$(ROOT)/include -I$(ROOT)/src/fracture -isystem $(OBJ)/sysinc
CFLAGS := -std=c99 -O2 -Wall -Wextra -Werror -I$(ROOT)/include

# EXPORTS (from the script): every function meshbits.h declares, as _mb_name,...
LDFLAGS := -O3 -fwasm-exceptions -sMODULARIZE=1 -sEXPORT_ES6=1 -sEXPORT_NAME=createMeshbitsModule \
  -sENVIRONMENT=web,worker -sALLOW_MEMORY_GROWTH=1 -sMAXIMUM_MEMORY=4GB -sFILESYSTEM=0 \
  -sEXPORTED_FUNCTIONS=$(EXPORTS),_malloc,_free,_mb_js_layout -sINCOMING_MODULE_JS_API=wasmBinary,instantiateWasm,print,printErr

all: $(DIST)/meshbits.mjs

$(DIST)/meshbits.mjs: $(OBJS) $(ROOT)/include/meshbits/meshbits.h
	@mkdir -p $(DIST)
	$(EMXX) $(LDFLAGS) $(OBJS) -o $@

$(OBJ)/sysinc/glm:
	@mkdir -p $(OBJ)/sysinc
	ln -sfn /usr/include/glm $@

$(OBJ)/%.o: $(ROOT)/%.cpp | $(OBJ)/sysinc/glm
	@mkdir -p $(dir $@)
	$(EMXX) $(CXXFLAGS) -MMD -MP -c $< -o $@

$(OBJ)/web/src/wasm_layout.o: $(ROOT)/web/src/wasm_layout.c
	@mkdir -p $(dir $@)
	$(EMCC) $(CFLAGS) -MMD -MP -c $< -o $@

-include $(OBJS:.o=.d)
.PHONY: all
