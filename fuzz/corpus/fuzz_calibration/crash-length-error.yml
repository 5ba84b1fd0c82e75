%YAML:1.0
---
image_width: 672
image_height: 608
K0: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1000., 0., 336., 0., 1000., 304., 0., 0., 1. ]
D0: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
K1: !!opencv-matrix
   rows: 3
   cols: 3
   dt: d
   data: [ 1000., 0., 336., 0., 1000., 304., 0., 0., 1. ]
D1: !!opencv-matrix
   rows: 1
   cols: 5
   dt: d
   data: [ 0., 0., 0., 0., 0. ]
R: !!opencv-matrix
   rows: 3
   :3cs ol
   dt: d
   data: [ 9.6694772344013491e-01, -4.1786658643739379e-02,
       2.5152728538536706e-01, 4.1786658643739392e-02,
       9.9911226677770870e-01, 5.3435506641743569e-03,
       -2.5152728538536706e-01, ÆÑÌË35506641743707e-03,
       9.6783545666242654e-01 ]
T: !!opencv-matrix
   rows: 3
   cols: 1
   dt: d
   data: [ -6.9419175466353178e-01, -1.4747699463354191e-02,
       8.8771127725772558e-02 ]
