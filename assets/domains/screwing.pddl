; The human-robot screwing task of thesis §6.3.5, Table 6.2. The robot only has an electric
; screwdriver and fastens screws; the human places the three screws s1–s2–s3 and removes the
; lamp (which takes the screws out of place) at any time.
; fasten(?s): pre screw(?s), in-place(?s); add fastened(?s).
; place-screws(?s1, ?s2, ?s3): add in-place(?s1), in-place(?s2), in-place(?s3).
; remove-lamp: del in-place(s1), in-place(s2), in-place(s3).
(define (domain screwing)
  (:requirements :strips :typing)
  (:types component)
  (:constants s1 s2 s3 - component) ; the lamp's three screws (remove-lamp names them)
  (:predicates
    (screw ?c - component)     ; ?c is a screw (the robot fastens nothing else)
    (in-place ?c - component)  ; ?c has been put in place by the human
    (fastened ?c - component)) ; the robot has fastened ?c
  (:action fasten ; robot
    :parameters (?s - component)
    :precondition (and (screw ?s) (in-place ?s))
    :effect (fastened ?s))
  (:action place-screws ; human
    :parameters (?s1 ?s2 ?s3 - component)
    :effect (and (in-place ?s1) (in-place ?s2) (in-place ?s3)))
  (:action remove-lamp ; human
    :parameters ()
    :effect (and (not (in-place s1)) (not (in-place s2)) (not (in-place s3)))))
