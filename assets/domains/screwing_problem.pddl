; Fasten the lamp's three screws. The light bulb is a component the human installs; it is not
; a screw, so the robot may not fasten it.
(define (problem fasten-lamp-screws)
  (:domain screwing)
  (:objects bulb - component)
  (:init
    (screw s1)
    (screw s2)
    (screw s3))
  (:goal (and (fastened s1) (fastened s2) (fastened s3))))
