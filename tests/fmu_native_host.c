/* A minimal native (C) FMI 2.0 co-simulation host, used by tests/test_fmu_portable.py to
 * show how a non-Python tool runs the vbfmu FMUs: libpython preloaded, numpy on PYTHONPATH.
 *
 *   host UNZIPPED_FMU_DIR MODEL_ID GUID STEPS H VR=VALUE ... -- OUT_VR ...
 *
 * Sets the Real start values, steps STEPS times with step H and prints the requested
 * outputs after each step (one line per step). */
#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <stdarg.h>
typedef void* C;
typedef struct { void (*logger)(void*, const char*, int, const char*, const char*, ...);
  void* (*alloc)(size_t, size_t); void (*free)(void*); void* stepFinished; void* env; } CB;
static void logger(void* e, const char* i, int s, const char* c, const char* m, ...) {
  va_list ap; va_start(ap, m); fprintf(stderr, "[%d] ", s); vfprintf(stderr, m, ap); fprintf(stderr, "\n"); va_end(ap); }
int main(int argc, char** argv) {
  char path[4096], uri[4096]; snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
  snprintf(uri, sizeof uri, "file://%s/resources", argv[1]);
  void* h = dlopen(path, RTLD_NOW | RTLD_LOCAL); if (!h) { fprintf(stderr, "%s\n", dlerror()); return 1; }
  C (*inst)(const char*, int, const char*, const char*, const CB*, int, int) = dlsym(h, "fmi2Instantiate");
  int (*setup)(C, int, double, double, int, double) = dlsym(h, "fmi2SetupExperiment");
  int (*enter)(C) = dlsym(h, "fmi2EnterInitializationMode"); int (*exitm)(C) = dlsym(h, "fmi2ExitInitializationMode");
  int (*setr)(C, const unsigned*, size_t, const double*) = dlsym(h, "fmi2SetReal");
  int (*getr)(C, const unsigned*, size_t, double*) = dlsym(h, "fmi2GetReal");
  int (*step)(C, double, double, int) = dlsym(h, "fmi2DoStep");
  int (*term)(C) = dlsym(h, "fmi2Terminate"); void (*freei)(C) = dlsym(h, "fmi2FreeInstance");
  CB cb = { logger, calloc, free, NULL, NULL };
  C c = inst("native", 1, argv[3], uri, &cb, 0, 1); if (!c) { fprintf(stderr, "instantiate failed\n"); return 1; }
  int steps = atoi(argv[4]); double dt = atof(argv[5]); int i = 6;
  setup(c, 0, 0, 0, 0, 0); enter(c);
  for (; i < argc && strcmp(argv[i], "--"); i++) { unsigned vr; double v; sscanf(argv[i], "%u=%lf", &vr, &v); setr(c, &vr, 1, &v); }
  if (exitm(c) > 1) { fprintf(stderr, "exit init failed\n"); return 1; }
  i++; int no = argc - i; unsigned ov[64]; double out[64]; for (int k = 0; k < no; k++) ov[k] = atoi(argv[i + k]);
  for (int k = 0; k < steps; k++) { if (step(c, k * dt, dt, 1) > 1) { fprintf(stderr, "doStep failed\n"); return 1; }
    getr(c, ov, no, out); for (int j = 0; j < no; j++) printf("%.17g%s", out[j], j + 1 < no ? " " : "\n"); }
  term(c); freei(c); return 0; }
