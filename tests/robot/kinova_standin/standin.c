/*
 * A stand-in for Kinova's JACO SDK (Gen2): the same exported functions and struct ABI as the command
 * layer, plus a separate comm layer that the command layer opens by bare name in InitAPI, as the real
 * one does. It simulates one or more arms well enough to test a driver against:
 *
 *   - a 100 Hz controller, advanced lazily from CLOCK_MONOTONIC on every call: each ANGULAR_VELOCITY
 *     point in the FIFO (2000 points) drives the joints for one 10 ms cycle, then the arm stops when the
 *     FIFO runs dry; ANGULAR_POSITION points move towards their target at the limitation speed; MoveHome
 *     drives to the Home pose and sets RetractType READY_STANDBY; fingers move in position mode and stall
 *     against a configurable obstacle, and, like the hand's own position loop, keep driving towards the
 *     last finger target after the point is done, so a finger whose obstacle goes away (an object slipping
 *     out of the hand) runs on to that target;
 *   - GetAngularVelocity reports half the true velocity (the firmware quirk), optionally with negative
 *     speeds encoded as 180..360;
 *   - every Send*Trajectory point is recorded with its arrival time, every call is counted;
 *   - any function can be made to return an error code (e.g. 1015) or to stall for some milliseconds.
 *
 * Build (the tests do this with gcc into a tmp dir):
 *   comm layer:    gcc -shared -fPIC -DSTANDIN_COMM_LAYER -Wl,-soname,USBCommLayerUbuntu.so -o USBCommLayerUbuntu.so
 *   command layer: gcc -shared -fPIC -o Kinova.API.USBCommandLayerUbuntu.so ... -ldl -lpthread
 * Add -DSTANDIN_ETHERNET to both for the Ethernet flavour (symbols prefixed Ethernet_ /
 * Ethernet_Communication_, libraries EthCommLayerUbuntu.so / Kinova.API.EthCommandLayerUbuntu.so).
 * Functions named Standin_* are the test's control panel; they are not part of the SDK.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define EXPORT __attribute__((visibility("default")))

/* ---- ABI: struct layouts of KinovaTypes.h and Kinova.API.*CommLayerUbuntu.h ----------------------- */
typedef struct { float Actuator1, Actuator2, Actuator3, Actuator4, Actuator5, Actuator6, Actuator7; } AngularInfo;
typedef struct { float X, Y, Z, ThetaX, ThetaY, ThetaZ; } CartesianInfo;
typedef struct { float Finger1, Finger2, Finger3; } FingersPosition;
typedef struct { AngularInfo Actuators; FingersPosition Fingers; } AngularPosition;
typedef struct { CartesianInfo Coordinates; FingersPosition Fingers; } CartesianPosition;
typedef struct {
    float speedParameter1, speedParameter2, speedParameter3;
    float forceParameter1, forceParameter2, forceParameter3;
    float accelerationParameter1, accelerationParameter2, accelerationParameter3;
} Limitation;
typedef struct {
    int Type;
    float Delay;
    CartesianInfo CartesianPosition;
    AngularInfo Actuators;
    int HandMode;
    FingersPosition Fingers;
} UserPosition;
typedef struct { UserPosition Position; int LimitationsActive; int SynchroType; Limitation Limitations; } TrajectoryPoint;
typedef struct { unsigned int TrajectoryCount; float UsedPercentage; unsigned int MaxSize; } TrajectoryFIFO;
typedef struct {
    float Voltage, Current, AccelerationX, AccelerationY, AccelerationZ;
    float ActuatorTemp1, ActuatorTemp2, ActuatorTemp3, ActuatorTemp4, ActuatorTemp5, ActuatorTemp6, ActuatorTemp7;
    float FingerTemp1, FingerTemp2, FingerTemp3;
} SensorsInfo;
typedef struct {
    unsigned char Finger1Status, Finger2Status, Finger3Status, RetractType, RetractComplexity, ControlEnableStatus,
        ControlActiveModule, ControlFrameType, CartesianFaultState, ForceControlStatus, CurrentLimitationStatus,
        RobotType, RobotEdition, TorqueSensorsStatus;
} QuickStatus;
#define SERIAL_LENGTH 20
#define MAX_KINOVA_DEVICE 20
typedef struct {
    char SerialNumber[SERIAL_LENGTH];
    char Model[SERIAL_LENGTH];
    int VersionMajor, VersionMinor, VersionRelease, DeviceType, DeviceID;
} KinovaDevice;
typedef struct {
    unsigned long localIpAddress, subnetMask, robotIpAddress;
    unsigned short localCmdport, localBcastPort, robotPort;
    unsigned long rxTimeOutInMs;
} EthernetCommConfig;

_Static_assert(sizeof(AngularInfo) == 28, "AngularInfo");
_Static_assert(sizeof(CartesianInfo) == 24, "CartesianInfo");
_Static_assert(sizeof(FingersPosition) == 12, "FingersPosition");
_Static_assert(sizeof(AngularPosition) == 40, "AngularPosition");
_Static_assert(sizeof(CartesianPosition) == 36, "CartesianPosition");
_Static_assert(sizeof(Limitation) == 36, "Limitation");
_Static_assert(sizeof(UserPosition) == 76, "UserPosition");
_Static_assert(sizeof(TrajectoryPoint) == 120, "TrajectoryPoint");
_Static_assert(sizeof(TrajectoryFIFO) == 12, "TrajectoryFIFO");
_Static_assert(sizeof(SensorsInfo) == 60, "SensorsInfo");
_Static_assert(sizeof(QuickStatus) == 14, "QuickStatus");
_Static_assert(sizeof(KinovaDevice) == 60, "KinovaDevice");
_Static_assert(sizeof(EthernetCommConfig) == (sizeof(unsigned long) == 8 ? 40 : 20), "EthernetCommConfig");

/* ---- error codes used here ------------------------------------------------------------------------- */
#define NO_ERROR_KINOVA 1
#define ERROR_NOT_INITIALIZED 1010
#define ERROR_NO_DEVICE_FOUND 1015
#define ERROR_OPERATION_INCOMPLETED 1016
#define ERROR_LOAD_COMM_DLL 2002
#define ERROR_INIT_COMM_METHOD 2006
#define ERROR_INVALID_PARAM 2100
#define ERROR_API_NOT_INITIALIZED 2101

#ifdef STANDIN_ETHERNET
#define API(name) Ethernet_##name
#define COMM(name) Ethernet_Communication_##name
#define COMM_LAYER_FILE "EthCommLayerUbuntu.so"
#define COMM_SYMBOL_PREFIX "Ethernet_Communication_"
#else
#define API(name) name
#define COMM(name) name
#define COMM_LAYER_FILE "USBCommLayerUbuntu.so"
#define COMM_SYMBOL_PREFIX ""
#endif

#ifdef STANDIN_COMM_LAYER
/* ======================================================================================================
 * The comm layer: owns "the bus", i.e. which arms are plugged in.
 * ==================================================================================================== */
static int device_count = 1;
static int comm_open = 0;

EXPORT int COMM(InitCommunication)(void) {
    comm_open = 1;
    return device_count > 0 ? NO_ERROR_KINOVA : ERROR_NO_DEVICE_FOUND;
}

EXPORT int COMM(CloseCommunication)(void) {
    comm_open = 0;
    return NO_ERROR_KINOVA;
}

EXPORT int COMM(GetDeviceCount)(int *result) {
    *result = device_count > 0 ? NO_ERROR_KINOVA : ERROR_NO_DEVICE_FOUND;
    return device_count;
}

/* Fills list[0..n) with the simulated arms; returns n. */
EXPORT int Standin_CommListDevices(KinovaDevice *list, int max) {
    int n = device_count < max ? device_count : max;
    for (int i = 0; i < n; i++) {
        memset(&list[i], 0, sizeof(KinovaDevice));
        snprintf(list[i].SerialNumber, SERIAL_LENGTH, "STANDIN-%04d", i + 1);
        snprintf(list[i].Model, SERIAL_LENGTH, "JACO2 j2n6s200");
        list[i].VersionMajor = 6;
        list[i].VersionMinor = 2;
        list[i].VersionRelease = 5;
        list[i].DeviceType = 3;
        list[i].DeviceID = i;
    }
    return n;
}

EXPORT void Standin_SetDeviceCount(int n) { device_count = n < 0 ? 0 : (n > MAX_KINOVA_DEVICE ? MAX_KINOVA_DEVICE : n); }
EXPORT int Standin_CommIsOpen(void) { return comm_open; }

#else
/* ======================================================================================================
 * The command layer.
 * ==================================================================================================== */
#define DOF 6
#define DT 0.01              /* controller cycle, s */
#define FIFO_SIZE 2000
#define LOG_SIZE 40000
#define SEQ_SIZE 65536
#define FINGER_CLOSED 6800.0f
#define POSITION_TOL 0.01f   /* deg */

enum {
    F_InitAPI, F_InitEthernetAPI, F_CloseAPI, F_RefresDevicesList, F_GetDevices, F_SetActiveDevice, F_GetAPIVersion,
    F_StartControlAPI, F_StopControlAPI, F_SetAngularControl, F_SetCartesianControl, F_EraseAllTrajectories,
    F_MoveHome, F_InitFingers, F_SendBasicTrajectory, F_SendAdvanceTrajectory, F_GetAngularPosition,
    F_GetAngularVelocity, F_GetAngularCommand, F_GetCartesianPosition, F_GetGlobalTrajectoryInfo, F_GetSensorsInfo,
    F_GetQuickStatus, F_COUNT
};
static const char *fn_names[F_COUNT] = {
    "InitAPI", "InitEthernetAPI", "CloseAPI", "RefresDevicesList", "GetDevices", "SetActiveDevice", "GetAPIVersion",
    "StartControlAPI", "StopControlAPI", "SetAngularControl", "SetCartesianControl", "EraseAllTrajectories",
    "MoveHome", "InitFingers", "SendBasicTrajectory", "SendAdvanceTrajectory", "GetAngularPosition",
    "GetAngularVelocity", "GetAngularCommand", "GetCartesianPosition", "GetGlobalTrajectoryInfo", "GetSensorsInfo",
    "GetQuickStatus",
};

static const float home_deg[DOF] = {275.29f, 167.58f, 57.41f, 240.83f, 82.84f, 75.82f}; /* the Home pose */
static const float max_speed[DOF] = {36, 36, 36, 48, 48, 48};                         /* deg/s */

static pthread_mutex_t mu = PTHREAD_MUTEX_INITIALIZER;

/* comm layer, opened by bare name in InitAPI */
static void *comm_handle = NULL;
static int (*comm_init)(void), (*comm_close)(void), (*comm_list)(KinovaDevice *, int);

/* session */
static int api_initialised, control_on, angular_mode, active_device, fingers_initialised;
static char active_serial[SERIAL_LENGTH];
static EthernetCommConfig eth_config;

/* simulated arm */
static float angles[DOF], true_vel[DOF], fingers[3], finger_obstacle;
static float finger_goal[3]; /* the last position-mode finger target, held after its point is done */
static float home_speed, default_speed, finger_speed;
static int homing, retract_type, negative_speed_encoding;
static TrajectoryPoint fifo[FIFO_SIZE];
static int fifo_head, fifo_count, has_current;
static TrajectoryPoint current;
static double t0;
static long ticks_done;

/* recording and fault injection */
typedef struct { double t; int function; TrajectoryPoint point; } LoggedCommand;
static LoggedCommand command_log[LOG_SIZE];
static int command_count;
static long call_counts[F_COUNT];
static char call_sequence[SEQ_SIZE];
static size_t call_sequence_len;
static int error_code[F_COUNT];
static long error_after[F_COUNT];
static int delay_ms[F_COUNT];

static double now_s(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static float *actuator(AngularInfo *a, int j) { return &a->Actuator1 + j; }
static float *finger(FingersPosition *f, int i) { return &f->Finger1 + i; }
static float clampf(float v, float lo, float hi) { return v < lo ? lo : (v > hi ? hi : v); }

static void reset_state(void) {
    api_initialised = control_on = angular_mode = fingers_initialised = 0;
    active_device = -1;
    memset(active_serial, 0, sizeof active_serial);
    memset(&eth_config, 0, sizeof eth_config);
    for (int j = 0; j < DOF; j++) { angles[j] = home_deg[j]; true_vel[j] = 0; }
    fingers[0] = fingers[1] = fingers[2] = 0;
    finger_goal[0] = finger_goal[1] = finger_goal[2] = 0;
    finger_obstacle = 1e9f;
    home_speed = 20.0f;
    default_speed = 20.0f;
    finger_speed = 6800.0f;
    homing = 0;
    retract_type = 6; /* NOT_INITIALIZED until homed */
    negative_speed_encoding = 0;
    fifo_head = fifo_count = has_current = 0;
    t0 = now_s();
    ticks_done = 0;
    command_count = 0;
    memset(call_counts, 0, sizeof call_counts);
    call_sequence[0] = 0;
    call_sequence_len = 0;
    for (int i = 0; i < F_COUNT; i++) { error_code[i] = NO_ERROR_KINOVA; error_after[i] = 0; delay_ms[i] = 0; }
}

static int lookup(const char *name) {
    for (int i = 0; i < F_COUNT; i++)
        if (strcmp(fn_names[i], name) == 0) return i;
    return -1;
}

/* Moves *v towards target by at most step; returns 1 when there. */
static int approach(float *v, float target, float step) {
    float d = target - *v;
    if (fabsf(d) <= step) { *v = target; return 1; }
    *v += d > 0 ? step : -step;
    return 0;
}

/* Where finger i comes to rest: its goal, or the obstacle it stalls against. */
static float finger_stop(int i) { return finger_goal[i] > finger_obstacle ? finger_obstacle : finger_goal[i]; }

/* Moves the fingers towards their goals; the obstacle stops them closing. Returns 1 when done (stalled = done). */
static int track_finger_goals(void) {
    int done = 1;
    for (int i = 0; i < 3; i++)
        if (!approach(&fingers[i], finger_stop(i), finger_speed * (float)DT)) done = 0;
    return done;
}

static int move_fingers(const FingersPosition *target) {
    for (int i = 0; i < 3; i++) finger_goal[i] = clampf(*finger((FingersPosition *)target, i), 0, FINGER_CLOSED);
    return track_finger_goals();
}

/* 1 when every finger stands at its goal or against the obstacle: nothing for the hand's loop to do. */
static int fingers_settled(void) {
    for (int i = 0; i < 3; i++)
        if (fingers[i] != finger_stop(i)) return 0;
    return 1;
}

/* One 10 ms controller cycle. */
static void tick(void) {
    float step[DOF] = {0};
    int homing_tick = homing, fingers_driven = 0;
    if (control_on) {
        if (homing) {
            int there = 1;
            for (int j = 0; j < DOF; j++) {
                float before = angles[j];
                there &= approach(&angles[j], home_deg[j], home_speed * (float)DT);
                step[j] = angles[j] - before;
                angles[j] = before;
            }
            if (there) { homing = 0; retract_type = 1; /* READY_STANDBY */ }
        } else {
            if (!has_current && fifo_count > 0) {
                current = fifo[fifo_head];
                fifo_head = (fifo_head + 1) % FIFO_SIZE;
                fifo_count--;
                has_current = 1;
            }
            if (has_current) {
                UserPosition *p = &current.Position;
                if (p->Type == 8) { /* ANGULAR_VELOCITY: one cycle per point */
                    for (int j = 0; j < DOF; j++)
                        step[j] = clampf(*actuator(&p->Actuators, j), -max_speed[j], max_speed[j]) * (float)DT;
                    if (p->HandMode == 2) { /* VELOCITY_MODE */
                        for (int i = 0; i < 3; i++) {
                            fingers[i] = clampf(fingers[i] + *finger(&p->Fingers, i) * (float)DT, 0,
                                               finger_obstacle < FINGER_CLOSED ? finger_obstacle : FINGER_CLOSED);
                            finger_goal[i] = fingers[i];
                        }
                        fingers_driven = 1;
                    }
                    has_current = 0;
                } else if (p->Type == 2) { /* ANGULAR_POSITION */
                    int there = 1;
                    for (int j = 0; j < DOF; j++) {
                        float speed = default_speed;
                        if (current.LimitationsActive)
                            speed = j < 3 ? current.Limitations.speedParameter1 : current.Limitations.speedParameter2;
                        speed = clampf(speed, 0, max_speed[j]);
                        float a = angles[j];
                        there &= approach(&a, *actuator(&p->Actuators, j), speed * (float)DT);
                        step[j] = a - angles[j];
                    }
                    if (p->HandMode == 1) { there &= move_fingers(&p->Fingers); fingers_driven = 1; } /* POSITION_MODE */
                    if (there) has_current = 0;
                } else {
                    has_current = 0; /* Cartesian and other point types are not simulated: dropped */
                }
            }
        }
    }
    if (control_on && !fingers_driven) track_finger_goals();
    int moved = 0;
    for (int j = 0; j < DOF; j++) {
        angles[j] += step[j];
        true_vel[j] = step[j] / (float)DT;
        moved |= step[j] != 0;
    }
    if (moved && !homing_tick && retract_type == 1) retract_type = 5; /* NORMAL_STANDBY: left Home */
}

static void advance(void) {
    long due = (long)((now_s() - t0) / DT);
    long n = due - ticks_done;
    if (n <= 0) return;
    if (!homing && !has_current && fifo_count == 0 && fingers_settled()) { /* idle: nothing to integrate */
        for (int j = 0; j < DOF; j++) true_vel[j] = 0;
        ticks_done = due;
        return;
    }
    if (n > 100000) { ticks_done = due - 100000; n = 100000; }
    for (long i = 0; i < n; i++) tick();
    ticks_done = due;
}

/* Entry of every SDK function: optional stall, then lock, count, integrate, inject errors.
 * Returns NO_ERROR_KINOVA with the lock held, or an error code with the lock released. */
static int enter(int id, int needs_api) {
    int delay;
    pthread_mutex_lock(&mu);
    delay = delay_ms[id];
    pthread_mutex_unlock(&mu);
    if (delay > 0) usleep((useconds_t)delay * 1000);
    pthread_mutex_lock(&mu);
    call_counts[id]++;
    size_t len = strlen(fn_names[id]);
    if (call_sequence_len + len + 2 < SEQ_SIZE) {
        memcpy(call_sequence + call_sequence_len, fn_names[id], len);
        call_sequence_len += len;
        call_sequence[call_sequence_len++] = ' ';
        call_sequence[call_sequence_len] = 0;
    }
    advance();
    int rc = NO_ERROR_KINOVA;
    if (error_code[id] != NO_ERROR_KINOVA && call_counts[id] > error_after[id]) rc = error_code[id];
    else if (needs_api && !api_initialised) rc = ERROR_API_NOT_INITIALIZED;
    if (rc != NO_ERROR_KINOVA) pthread_mutex_unlock(&mu);
    return rc;
}

static int leave(int rc) {
    pthread_mutex_unlock(&mu);
    return rc;
}

static int open_comm_layer(void) {
    /* Bare name, like the real command layer: found only if already loaded (soname match) or on the
     * loader's search path. */
    comm_handle = dlopen(COMM_LAYER_FILE, RTLD_NOW | RTLD_GLOBAL);
    if (!comm_handle) return ERROR_LOAD_COMM_DLL;
    comm_init = (int (*)(void))dlsym(comm_handle, COMM_SYMBOL_PREFIX "InitCommunication");
    comm_close = (int (*)(void))dlsym(comm_handle, COMM_SYMBOL_PREFIX "CloseCommunication");
    comm_list = (int (*)(KinovaDevice *, int))dlsym(comm_handle, "Standin_CommListDevices");
    if (!comm_init || !comm_close || !comm_list) return ERROR_INIT_COMM_METHOD;
    int rc = comm_init();
    if (rc != NO_ERROR_KINOVA) return rc;
    api_initialised = 1;
    return NO_ERROR_KINOVA;
}

EXPORT int API(InitAPI)(void) {
    int rc = enter(F_InitAPI, 0);
    if (rc != NO_ERROR_KINOVA) return rc;
    return leave(open_comm_layer());
}

#ifdef STANDIN_ETHERNET
EXPORT int API(InitEthernetAPI)(EthernetCommConfig *config) {
    int rc = enter(F_InitEthernetAPI, 0);
    if (rc != NO_ERROR_KINOVA) return rc;
    if (!config || config->robotIpAddress == 0 || config->robotPort == 0) return leave(ERROR_INVALID_PARAM);
    eth_config = *config;
    return leave(open_comm_layer());
}
#endif

EXPORT int API(CloseAPI)(void) {
    int rc = enter(F_CloseAPI, 0);
    if (rc != NO_ERROR_KINOVA) return rc;
    if (comm_handle && comm_close) comm_close();
    api_initialised = control_on = 0;
    active_device = -1;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(RefresDevicesList)(void) {
    int rc = enter(F_RefresDevicesList, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    return leave(NO_ERROR_KINOVA);
}

/* Returns the count; the error goes to *result. */
EXPORT int API(GetDevices)(KinovaDevice devices[MAX_KINOVA_DEVICE], int *result) {
    int rc = enter(F_GetDevices, 1);
    if (rc != NO_ERROR_KINOVA) { *result = rc; return 0; }
    int n = comm_list(devices, MAX_KINOVA_DEVICE);
    *result = n > 0 ? NO_ERROR_KINOVA : ERROR_NO_DEVICE_FOUND;
    leave(NO_ERROR_KINOVA);
    return n;
}

EXPORT int API(SetActiveDevice)(KinovaDevice device) {
    int rc = enter(F_SetActiveDevice, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    KinovaDevice list[MAX_KINOVA_DEVICE];
    int n = comm_list(list, MAX_KINOVA_DEVICE);
    for (int i = 0; i < n; i++) {
        if (strncmp(list[i].SerialNumber, device.SerialNumber, SERIAL_LENGTH) == 0) {
            active_device = i;
            memcpy(active_serial, device.SerialNumber, SERIAL_LENGTH);
            active_serial[SERIAL_LENGTH - 1] = 0;
            return leave(NO_ERROR_KINOVA);
        }
    }
    return leave(ERROR_NO_DEVICE_FOUND);
}

EXPORT int API(GetAPIVersion)(int v[3]) {
    int rc = enter(F_GetAPIVersion, 0);
    if (rc != NO_ERROR_KINOVA) return rc;
    v[0] = 5; v[1] = 2; v[2] = 0;
    return leave(NO_ERROR_KINOVA);
}

/* Functions that need an active arm. */
#define NEED_DEVICE() do { if (active_device < 0) return leave(ERROR_NO_DEVICE_FOUND); } while (0)

EXPORT int API(StartControlAPI)(void) {
    int rc = enter(F_StartControlAPI, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    control_on = 1;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(StopControlAPI)(void) {
    int rc = enter(F_StopControlAPI, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    control_on = 0;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(SetAngularControl)(void) {
    int rc = enter(F_SetAngularControl, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    angular_mode = 1;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(SetCartesianControl)(void) {
    int rc = enter(F_SetCartesianControl, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    angular_mode = 0;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(EraseAllTrajectories)(void) {
    int rc = enter(F_EraseAllTrajectories, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    fifo_head = fifo_count = has_current = 0;
    homing = 0;
    for (int j = 0; j < DOF; j++) true_vel[j] = 0;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(MoveHome)(void) {
    int rc = enter(F_MoveHome, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    fifo_head = fifo_count = has_current = 0;
    homing = 1;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(InitFingers)(void) {
    int rc = enter(F_InitFingers, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    fingers_initialised = 1;
    fingers[0] = fingers[1] = fingers[2] = 0; /* initialisation ends with the hand open */
    finger_goal[0] = finger_goal[1] = finger_goal[2] = 0;
    return leave(NO_ERROR_KINOVA);
}

static int push_point(int id, const TrajectoryPoint *p) {
    if (command_count < LOG_SIZE) {
        command_log[command_count].t = now_s();
        command_log[command_count].function = id;
        command_log[command_count].point = *p;
        command_count++;
    }
    if (fifo_count >= FIFO_SIZE) return ERROR_OPERATION_INCOMPLETED;
    fifo[(fifo_head + fifo_count) % FIFO_SIZE] = *p;
    fifo_count++;
    return NO_ERROR_KINOVA;
}

EXPORT int API(SendBasicTrajectory)(TrajectoryPoint point) {
    int rc = enter(F_SendBasicTrajectory, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    return leave(push_point(F_SendBasicTrajectory, &point));
}

EXPORT int API(SendAdvanceTrajectory)(TrajectoryPoint point) {
    int rc = enter(F_SendAdvanceTrajectory, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    return leave(push_point(F_SendAdvanceTrajectory, &point));
}

EXPORT int API(GetAngularPosition)(AngularPosition *out) {
    int rc = enter(F_GetAngularPosition, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    memset(out, 0, sizeof *out);
    for (int j = 0; j < DOF; j++) *actuator(&out->Actuators, j) = angles[j];
    for (int i = 0; i < 3; i++) *finger(&out->Fingers, i) = fingers[i];
    return leave(NO_ERROR_KINOVA);
}

/* The firmware quirk: half the true velocity; optionally negative speeds encoded as 360 + v. */
EXPORT int API(GetAngularVelocity)(AngularPosition *out) {
    int rc = enter(F_GetAngularVelocity, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    memset(out, 0, sizeof *out);
    for (int j = 0; j < DOF; j++) {
        float half = true_vel[j] / 2.0f;
        if (negative_speed_encoding && half < 0) half += 360.0f;
        *actuator(&out->Actuators, j) = half;
    }
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(GetAngularCommand)(AngularPosition *out) {
    int rc = enter(F_GetAngularCommand, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    memset(out, 0, sizeof *out);
    for (int j = 0; j < DOF; j++)
        *actuator(&out->Actuators, j) =
            has_current && current.Position.Type == 2 ? *actuator(&current.Position.Actuators, j) : angles[j];
    for (int i = 0; i < 3; i++) *finger(&out->Fingers, i) = fingers[i];
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(GetCartesianPosition)(CartesianPosition *out) { /* not simulated: zeros */
    int rc = enter(F_GetCartesianPosition, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    memset(out, 0, sizeof *out);
    for (int i = 0; i < 3; i++) *finger(&out->Fingers, i) = fingers[i];
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(GetGlobalTrajectoryInfo)(TrajectoryFIFO *out) {
    int rc = enter(F_GetGlobalTrajectoryInfo, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    out->TrajectoryCount = (unsigned)(fifo_count + has_current);
    out->UsedPercentage = 100.0f * fifo_count / FIFO_SIZE;
    out->MaxSize = FIFO_SIZE;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(GetSensorsInfo)(SensorsInfo *out) {
    int rc = enter(F_GetSensorsInfo, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    memset(out, 0, sizeof *out);
    out->Voltage = 24.0f;
    out->Current = 0.5f;
    out->AccelerationZ = -1.0f;
    return leave(NO_ERROR_KINOVA);
}

EXPORT int API(GetQuickStatus)(QuickStatus *out) {
    int rc = enter(F_GetQuickStatus, 1);
    if (rc != NO_ERROR_KINOVA) return rc;
    NEED_DEVICE();
    memset(out, 0, sizeof *out);
    out->Finger1Status = out->Finger2Status = (unsigned char)fingers_initialised;
    out->RetractType = (unsigned char)retract_type;
    out->ControlEnableStatus = (unsigned char)!control_on; /* 0 = ON */
    out->ControlActiveModule = (unsigned char)(angular_mode ? 1 : 3);
    out->RobotType = 3; /* JACOV2_6DOF_SERVICE */
    return leave(NO_ERROR_KINOVA);
}

/* ---- the test's control panel ----------------------------------------------------------------------- */
EXPORT void Standin_Reset(void) { pthread_mutex_lock(&mu); reset_state(); pthread_mutex_unlock(&mu); }

EXPORT void Standin_SetAngles(const float deg[DOF]) {
    pthread_mutex_lock(&mu);
    advance();
    for (int j = 0; j < DOF; j++) { angles[j] = deg[j]; true_vel[j] = 0; }
    pthread_mutex_unlock(&mu);
}

EXPORT void Standin_GetAngles(float deg[DOF]) {
    pthread_mutex_lock(&mu);
    advance();
    for (int j = 0; j < DOF; j++) deg[j] = angles[j];
    pthread_mutex_unlock(&mu);
}

EXPORT void Standin_GetFingers(float units[3]) {
    pthread_mutex_lock(&mu);
    advance();
    for (int i = 0; i < 3; i++) units[i] = fingers[i];
    pthread_mutex_unlock(&mu);
}

/* Makes `function` return `code` on every call after the next `after_calls` calls (code 1 clears). */
EXPORT int Standin_SetError(const char *function, int code, int after_calls) {
    int id = lookup(function);
    if (id < 0) return 0;
    pthread_mutex_lock(&mu);
    error_code[id] = code;
    error_after[id] = call_counts[id] + after_calls;
    pthread_mutex_unlock(&mu);
    return 1;
}

/* Makes every call of `function` stall for `ms` milliseconds before doing anything. */
EXPORT int Standin_SetDelay(const char *function, int ms) {
    int id = lookup(function);
    if (id < 0) return 0;
    pthread_mutex_lock(&mu);
    delay_ms[id] = ms;
    pthread_mutex_unlock(&mu);
    return 1;
}

EXPORT void Standin_SetNegativeSpeedEncoding(int on) { pthread_mutex_lock(&mu); negative_speed_encoding = on; pthread_mutex_unlock(&mu); }
EXPORT void Standin_SetHomeSpeed(float deg_s) { pthread_mutex_lock(&mu); home_speed = deg_s; pthread_mutex_unlock(&mu); }
EXPORT void Standin_SetFingerSpeed(float units_s) { pthread_mutex_lock(&mu); finger_speed = units_s; pthread_mutex_unlock(&mu); }
EXPORT void Standin_SetFingerObstacle(float units) { pthread_mutex_lock(&mu); finger_obstacle = units; pthread_mutex_unlock(&mu); }

EXPORT long Standin_CallCount(const char *function) {
    int id = lookup(function);
    if (id < 0) return -1;
    pthread_mutex_lock(&mu);
    long n = call_counts[id];
    pthread_mutex_unlock(&mu);
    return n;
}

/* Space-separated names of the calls so far, in order (the first 64 KiB). */
EXPORT int Standin_CallSequence(char *out, int cap) {
    pthread_mutex_lock(&mu);
    int n = (int)call_sequence_len < cap - 1 ? (int)call_sequence_len : cap - 1;
    memcpy(out, call_sequence, (size_t)n);
    out[n] = 0;
    pthread_mutex_unlock(&mu);
    return n;
}

EXPORT int Standin_CommandCount(void) { pthread_mutex_lock(&mu); int n = command_count; pthread_mutex_unlock(&mu); return n; }

/* Command i as (arrival time on CLOCK_MONOTONIC, function name, point); 0 if out of range. */
EXPORT int Standin_GetCommand(int i, double *t, char *function, int cap, TrajectoryPoint *point) {
    pthread_mutex_lock(&mu);
    int ok = i >= 0 && i < command_count;
    if (ok) {
        *t = command_log[i].t;
        snprintf(function, (size_t)cap, "%s", fn_names[command_log[i].function]);
        *point = command_log[i].point;
    }
    pthread_mutex_unlock(&mu);
    return ok;
}

EXPORT int Standin_FifoCount(void) {
    pthread_mutex_lock(&mu);
    advance();
    int n = fifo_count + has_current;
    pthread_mutex_unlock(&mu);
    return n;
}

EXPORT int Standin_ControlOn(void) { return control_on; }
EXPORT int Standin_ActiveSerial(char *out, int cap) { snprintf(out, (size_t)cap, "%s", active_serial); return active_device; }
EXPORT void Standin_EthernetConfig(EthernetCommConfig *out) { *out = eth_config; }
EXPORT double Standin_Now(void) { return now_s(); }

__attribute__((constructor)) static void standin_init(void) { reset_state(); }
#endif
