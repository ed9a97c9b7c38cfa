/* The spatial rows' Pinocchio model as plain data (benchmarks/spatial/spatial_bench.py writes one table of
 * it per robot, build/bench/spatial/<robot>/pin_model.h, from pinocchio.buildModelFromUrdf in Python with
 * the locked joints removed by buildReducedModel; spatial_pinocchio.cpp builds the pinocchio::Model from it
 * in C++ by hand: Pinocchio's prebuilt URDF parser is never called from the -march=native program).
 */
#ifndef SPATIAL_PIN_H
#define SPATIAL_PIN_H

typedef struct {
    const char *name;
    char kind;             /* 'R' revolute, 'P' prismatic */
    double axis[3];        /* joint axis in the joint frame (unit) */
    double rotation[9];    /* placement in the parent joint's frame: rotation, row-major */
    double translation[3]; /* placement: translation (m) */
    double mass;           /* the body carried by the joint (fixed children merged) */
    double lever[3];       /* its centre of mass in the joint frame (m) */
    double inertia[6];     /* about the centre of mass: xx, xy, xz, yy, yz, zz (kg m^2) */
} sp_pin_joint;

typedef struct {
    int joints;
    const sp_pin_joint *joint;
    const char *tool;            /* the tool frame's name */
    double tool_rotation[9];     /* the tool frame in the last joint's frame */
    double tool_translation[3];
    double gravity[3];           /* linear gravity in the base frame (m/s^2) */
} sp_pin_model;

#endif
