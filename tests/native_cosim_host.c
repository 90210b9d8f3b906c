/* A small native FMI 2.0 co-simulation master for the vbfmu native FMUs: a car and a
 * bridge coupled Gauss-Seidel like vbfmu's master (the car first on the bridge motion at
 * t_k with its rates and second rates, then the bridge on the car's force at t_k with
 * its rate and the second rate from the car's next rate), no Python anywhere (used by
 * tests/test_native_portable.py, also under valgrind).
 *
 *   native_cosim_host PLAN_FILE
 *
 * The plan file (written by the test) has one item per line:
 *   car DIR MODEL_ID GUID              bridge DIR MODEL_ID GUID
 *   steps N   h H   cycles C   short_steps M      (cycles after the first run M steps)
 *   car_real VR VALUE   car_bool VR 0|1   bridge_real VR VALUE   bridge_bool VR 0|1
 *   vr NAME VR1 VR2                     (the two contacts' value references of NAME)
 * Output: per cycle one line "cycle k t y1 y2 F1 F2 w1 w2 w_mid" after its last step. */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *C;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*alloc)(size_t, size_t);
    void (*free)(void *);
    void *stepFinished;
    void *env;
} CB;

typedef struct {
    void *lib;
    C c;
    C (*inst)(const char *, int, const char *, const char *, const CB *, int, int);
    int (*setup)(C, int, double, double, int, double);
    int (*enter)(C), (*exitm)(C), (*term)(C);
    int (*setr)(C, const unsigned *, size_t, const double *);
    int (*getr)(C, const unsigned *, size_t, double *);
    int (*setb)(C, const unsigned *, size_t, const int *);
    int (*step)(C, double, double, int);
    void (*freei)(C);
} FMU;

static void logger(void *e, const char *i, int s, const char *c, const char *m, ...)
{
    va_list ap;
    (void)e;
    (void)c;
    va_start(ap, m);
    fprintf(stderr, "[%s %d] ", i, s);
    vfprintf(stderr, m, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

static void *sym(void *lib, const char *name)
{
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "missing %s\n", name);
        exit(1);
    }
    return p;
}

static void load(FMU *f, const char *dir, const char *id)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    f->lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!f->lib) {
        fprintf(stderr, "%s\n", dlerror());
        exit(1);
    }
    *(void **)&f->inst = sym(f->lib, "fmi2Instantiate");
    *(void **)&f->setup = sym(f->lib, "fmi2SetupExperiment");
    *(void **)&f->enter = sym(f->lib, "fmi2EnterInitializationMode");
    *(void **)&f->exitm = sym(f->lib, "fmi2ExitInitializationMode");
    *(void **)&f->term = sym(f->lib, "fmi2Terminate");
    *(void **)&f->setr = sym(f->lib, "fmi2SetReal");
    *(void **)&f->getr = sym(f->lib, "fmi2GetReal");
    *(void **)&f->setb = sym(f->lib, "fmi2SetBoolean");
    *(void **)&f->step = sym(f->lib, "fmi2DoStep");
    *(void **)&f->freei = sym(f->lib, "fmi2FreeInstance");
}

#define CHECK(x)                                                                           \
    do {                                                                                   \
        if ((x) > 1) {                                                                     \
            fprintf(stderr, "%s failed at line %d\n", #x, __LINE__);                       \
            exit(1);                                                                       \
        }                                                                                  \
    } while (0)

#define MAXP 64
typedef struct {
    unsigned vr[MAXP];
    double val[MAXP];
    int n;
} Params;

typedef struct {
    char dir[2][4096], id[2][256], guid[2][128];
    long steps, short_steps;
    int cycles;
    double h;
    Params real[2], boolean[2];
    /* value references, two contacts each: car in w wd der_w der_wd der2_w der2_wd,
     * car out F der_F x y(dof) ; bridge in x v F der_F der2_F, bridge out w wd der_w
     * der_wd w_mid */
    unsigned cw[2], cwd[2], cdw[2], cdwd[2], cd2w[2], cd2wd[2], cF[2], cdF[2], cx[2], cy[2];
    unsigned bx[2], bv[2], bF[2], bdF[2], bd2F[2], bw[2], bwd[2], bdw[2], bdwd[2], bmid[2];
} Plan;

static void read_plan(const char *file, Plan *p)
{
    char key[64];
    FILE *f = fopen(file, "r");
    memset(p, 0, sizeof *p);
    if (!f) {
        perror(file);
        exit(1);
    }
    while (fscanf(f, "%63s", key) == 1) {
        int u = -1;
        if (!strcmp(key, "car")) u = 0;
        if (!strcmp(key, "bridge")) u = 1;
        if (u >= 0) {
            if (fscanf(f, "%4095s %255s %127s", p->dir[u], p->id[u], p->guid[u]) != 3) exit(1);
        } else if (!strcmp(key, "steps")) {
            if (fscanf(f, "%ld", &p->steps) != 1) exit(1);
        } else if (!strcmp(key, "short_steps")) {
            if (fscanf(f, "%ld", &p->short_steps) != 1) exit(1);
        } else if (!strcmp(key, "cycles")) {
            if (fscanf(f, "%d", &p->cycles) != 1) exit(1);
        } else if (!strcmp(key, "h")) {
            if (fscanf(f, "%lf", &p->h) != 1) exit(1);
        } else if (!strncmp(key, "car_", 4) || !strncmp(key, "bridge_", 7)) {
            Params *q;
            u = key[0] == 'c' ? 0 : 1;
            q = strstr(key, "_bool") ? &p->boolean[u] : &p->real[u];
            if (q->n >= MAXP || fscanf(f, "%u %lf", &q->vr[q->n], &q->val[q->n]) != 2) exit(1);
            q->n++;
        } else if (!strcmp(key, "vr")) {
            char name[64];
            unsigned a, b, *dst = NULL;
            if (fscanf(f, "%63s %u %u", name, &a, &b) != 3) exit(1);
#define VR(n, field) if (!strcmp(name, n)) dst = p->field
            VR("car.w", cw); VR("car.wd", cwd); VR("car.der_w", cdw); VR("car.der_wd", cdwd);
            VR("car.der2_w", cd2w); VR("car.der2_wd", cd2wd); VR("car.F", cF);
            VR("car.der_F", cdF); VR("car.x", cx); VR("car.y", cy);
            VR("bridge.x", bx); VR("bridge.v", bv); VR("bridge.F", bF); VR("bridge.der_F", bdF);
            VR("bridge.der2_F", bd2F); VR("bridge.w", bw); VR("bridge.wd", bwd);
            VR("bridge.der_w", bdw); VR("bridge.der_wd", bdwd); VR("bridge.w_mid", bmid);
#undef VR
            if (!dst) {
                fprintf(stderr, "unknown vr %s\n", name);
                exit(1);
            }
            dst[0] = a;
            dst[1] = b;
        } else {
            fprintf(stderr, "unknown plan key %s\n", key);
            exit(1);
        }
    }
    fclose(f);
}

static void set2(FMU *f, const unsigned *vr, double a, double b)
{
    double v[2];
    v[0] = a;
    v[1] = b;
    CHECK(f->setr(f->c, vr, 2, v));
}

static void get2(FMU *f, const unsigned *vr, double *v)
{
    CHECK(f->getr(f->c, vr, 2, v));
}

static void instantiate(FMU *f, const Plan *p, int u, const CB *cb)
{
    char uri[4200];
    int j;
    snprintf(uri, sizeof uri, "file://%s/resources", p->dir[u]);
    f->c = f->inst(u ? "bridge" : "car", 1, p->guid[u], uri, cb, 0, 0);
    if (!f->c) {
        fprintf(stderr, "instantiate failed\n");
        exit(1);
    }
    CHECK(f->setup(f->c, 0, 0.0, 0.0, 0, 0.0));
    CHECK(f->enter(f->c));
    CHECK(f->setr(f->c, p->real[u].vr, (size_t)p->real[u].n, p->real[u].val));
    for (j = 0; j < p->boolean[u].n; j++) {
        int b = p->boolean[u].val[j] != 0.0;
        CHECK(f->setb(f->c, &p->boolean[u].vr[j], 1, &b));
    }
}

int main(int argc, char **argv)
{
    Plan p;
    FMU car, br;
    CB cb = {logger, calloc, free, NULL, NULL};
    int cycle;
    if (argc != 2) {
        fprintf(stderr, "usage: %s PLAN_FILE\n", argv[0]);
        return 2;
    }
    read_plan(argv[1], &p);
    memset(&car, 0, sizeof car);
    memset(&br, 0, sizeof br);
    load(&car, p.dir[0], p.id[0]);
    load(&br, p.dir[1], p.id[1]);
    for (cycle = 0; cycle < p.cycles; cycle++) {
        const long steps = cycle == 0 ? p.steps : p.short_steps;
        double x[2], F[2], dF[2], F1[2], dF1[2], w[2], wd[2], dw[2], dwd[2];
        double dw_old[2], dwd_old[2], y[2], mid[2];
        long k;
        int j, init_pass;
        instantiate(&car, &p, 0, &cb);
        instantiate(&br, &p, 1, &cb);
        /* initialization: positions, then bridge motion to the car, the car's force to
         * the bridge, twice (in and after initialization mode) */
        for (init_pass = 0; init_pass < 2; init_pass++) {
            get2(&car, p.cx, x);     /* the bridge's speeds come with its plan values */
            set2(&br, p.bx, x[0], x[1]);
            get2(&br, p.bw, w);
            get2(&br, p.bwd, wd);
            get2(&br, p.bdw, dw);
            get2(&br, p.bdwd, dwd);
            set2(&car, p.cw, w[0], w[1]);
            set2(&car, p.cwd, wd[0], wd[1]);
            set2(&car, p.cdw, dw[0], dw[1]);
            set2(&car, p.cdwd, dwd[0], dwd[1]);
            get2(&car, p.cF, F);
            get2(&car, p.cdF, dF);
            set2(&br, p.bF, F[0], F[1]);
            set2(&br, p.bdF, dF[0], dF[1]);
            if (init_pass == 0) {
                CHECK(car.exitm(car.c));
                CHECK(br.exitm(br.c));
            }
        }
        for (j = 0; j < 2; j++) {
            dw_old[j] = dw[j];
            dwd_old[j] = dwd[j];
        }
        for (k = 0; k < steps; k++) {
            const double t = (double)k * p.h, t1 = (double)(k + 1) * p.h, h = t1 - t;
            /* the car on the bridge motion at t: value, rate, second rate */
            set2(&car, p.cw, w[0], w[1]);
            set2(&car, p.cwd, wd[0], wd[1]);
            set2(&car, p.cdw, dw[0], dw[1]);
            set2(&car, p.cdwd, dwd[0], dwd[1]);
            set2(&car, p.cd2w, k ? (dw[0] - dw_old[0]) / h : 0.0, k ? (dw[1] - dw_old[1]) / h : 0.0);
            set2(&car, p.cd2wd, k ? (dwd[0] - dwd_old[0]) / h : 0.0,
                 k ? (dwd[1] - dwd_old[1]) / h : 0.0);
            CHECK(car.step(car.c, t, h, 1));
            get2(&car, p.cF, F1);
            get2(&car, p.cdF, dF1);
            /* the bridge on the force at t, its rate, and the second rate towards t1 */
            set2(&br, p.bF, F[0], F[1]);
            set2(&br, p.bdF, dF[0], dF[1]);
            set2(&br, p.bd2F, (dF1[0] - dF[0]) / h, (dF1[1] - dF[1]) / h);
            CHECK(br.step(br.c, t, h, 1));
            for (j = 0; j < 2; j++) {
                F[j] = F1[j];
                dF[j] = dF1[j];
                dw_old[j] = dw[j];
                dwd_old[j] = dwd[j];
            }
            get2(&br, p.bw, w);
            get2(&br, p.bwd, wd);
            get2(&br, p.bdw, dw);
            get2(&br, p.bdwd, dwd);
        }
        get2(&car, p.cy, y);
        get2(&br, p.bmid, mid);
        printf("cycle %d %.17g %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n", cycle,
               (double)steps * p.h, y[0], y[1], F[0], F[1], w[0], w[1], mid[0]);
        CHECK(car.term(car.c));
        CHECK(br.term(br.c));
        car.freei(car.c);
        br.freei(br.c);
    }
    dlclose(car.lib);
    dlclose(br.lib);
    return 0;
}
