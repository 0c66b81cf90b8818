# The same five-bar in the format of Gepetto's example-parallel-robots:
# loops as pairs of frames, '3d' = point closure, motors by joint name.
# Keys other than closed_loop/type/name_mot are this package's optional keys.
closed_loop: [['end_effector', 'right_tip']]
type: ['3d']
name_mot: ['q1', 'q5']
name: five_bar
urdf: ../five_bar.urdf
gravity: [0.0, -9.81, 0.0]
poses:
  home: {q1: 1.9798834983170415, q2: -1.4510577000764302, q5: 1.1617091552727516, q4: 1.4510577000764302}
  upright: {q1: 1.2829793788484856, q2: 0.287816947946411, q5: 1.8586132747413076, q4: -0.287816947946411}
