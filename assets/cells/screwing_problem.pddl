; The screwing cell of `umbra sim screwing` (thesis §6.3.5, Fig 6.8): the robot and the human
; work on two products at once, the desk lamp (screws s1–s3, the domain's constants) and the
; e-bike gearbox (screws g1–g3). The human places the screws (place-screws) and removes the
; finished lamp (remove-lamp); the robot fastens every screw.
(define (problem hrc-lamp-and-gearbox)
  (:domain screwing)
  (:objects g1 g2 g3 bulb - component)
  (:init
    (screw s1) (screw s2) (screw s3)
    (screw g1) (screw g2) (screw g3))
  (:goal (and (fastened s1) (fastened s2) (fastened s3) (fastened g1) (fastened g2) (fastened g3))))
