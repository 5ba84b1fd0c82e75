%YAML:1.0
---
!!!!opencv-matrix
   rows: 3
 K0: -ma 0.
