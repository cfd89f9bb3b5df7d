%YAML:1.0
---
names:
   - "1"
   - "01"
K_1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1.1e+03, 0., 3.2e+02, 0., 1.1e+03, 2.4e+02, 0., 0., 1. ]
dist_1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ -0.1, 0.05, 0.001, 0.0005, 0. ]
K_01: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1500., 0., 960., 0., 1500., 540., 0., 0., 1. ]
H_01: 1080
W_01: 1920
R_1: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0.1, -0.2, 0.05 ]
T_1: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0.2, 1.1, 3.5 ]
Rot_01: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1., 0., 0., 0., 1., 0.,
       0., 0., 1. ]
T_01: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ 0., 0., 4. ]
