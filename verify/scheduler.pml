#define PENDING 0
#define RUNNING 1
#define DONE 2
#define FAILED 3
#define NONE 255

/* ---- the state (what SPIN stores) */
byte st[N];        /* status */
byte act[N];       /* actor + 1 while running, else 0 */
byte fails[N];     /* restorable failures counted against retries */
byte rest[N];      /* restore paths inserted */
bit  corr[N];      /* correct path inserted */
byte dec[C];       /* 0 undecided, else alternative + 1 */
bit  present[A];
byte level[A];
byte failures;     /* failures so far (the core's counter) */
byte lostf;        /* of them, tasks whose actor was lost (a loss is one event of the budget) */
bit  fin;          /* the final task is done */
bit  ended;        /* nothing runs any more */
bit  i2bad;        /* a covered failure made the final task unachievable */
bit  nrok[N];      /* derived: running and may fail non-restorably (a correct path, or the job can do without it) */

/* ---- the tables (constant) */
hidden byte fk[F]; hidden byte fref[F]; hidden short fend[F]; hidden byte fch[F]; hidden byte fmode[F]; hidden byte fcond[F];
hidden short froot[N]; hidden byte condk[N]; hidden byte serves[N]; hidden byte copyk[N];
hidden byte who_kind[N]; hidden byte who_actor[N]; hidden byte tlevel[N]; hidden byte retries[N];
hidden int  tres[N]; hidden byte has_restore[N]; hidden byte has_correct[N]; hidden byte human_task[N];
hidden byte topo[N]; hidden byte scan[N];
hidden byte chowner[C]; hidden short chat[C]; hidden byte chcorr[C];
hidden byte  a_human[A]; hidden byte a_optional[A];
byte start_present[A]; /* the scenario's actors: part of the state, so that scenarios never merge */

/* ---- derived, recomputed in every step (not stored) */
hidden byte  on_[N]; hidden byte ach[N]; hidden byte need[N]; hidden byte use[N]; hidden byte fon[F];
hidden byte  vd[F]; hidden byte va[F]; hidden byte live[F];
hidden byte lab[N]; hidden byte excl[C * N]; hidden byte entry[C * N]; hidden byte alive[C];
hidden int  held;   /* resources held */
hidden byte busy[A]; /* node + 1 */
hidden int qi, qj, qx, qy, qc, qa, qt, qr, cnt, pick, pickact, altn, alt, ok, changed, round, lost;
hidden byte waive, found, any;
hidden int qc2, qx2, qb, ok2, ok3;

inline who_ok(node, actor) {
  ok = (who_kind[node] == 0 && who_actor[node] == actor) || (who_kind[node] == 1 && a_human[actor]) ||
       (who_kind[node] == 2 && !a_human[actor]);
  ok = ok && present[actor] && (!a_human[actor] || level[actor] >= tlevel[node])
}

/* active nodes and formula nodes */
inline activate() {
  for (qx : 0 .. N-1) {
    on_[qx] = (condk[qx] == 0) || (condk[qx] == 1 && rest[serves[qx]] >= copyk[qx]) || (condk[qx] == 2 && corr[serves[qx]])
  }
  for (qi : 0 .. F-1) { fon[qi] = 0 }
  for (qx : 0 .. N-1) {
    if :: on_[qx] ->
      fon[froot[qx]] = 1;
      qi = froot[qx];
      do
      :: qi < fend[froot[qx]] ->
         if
         :: fon[qi] && fmode[qi] == 1 && !on_[fcond[qi]] -> fon[qi] = 0   /* an inactive gate reads true */
         :: else -> skip
         fi;
         if
         :: fon[qi] && (fk[qi] == 2 || fk[qi] == 3) ->
            qj = qi + 1; cnt = 0;
            do
            :: qj < fend[qi] ->
               fon[qj] = (fmode[qi] != 2 || corr[fcond[qi]] || cnt == 0);
               cnt++; qj = fend[qj]
            :: else -> break
            od
         :: else -> skip
         fi;
         qi++
      :: else -> break
      od
    :: else -> skip
    fi
  }
  for (qc : 0 .. C-1) {
    alive[qc] = (qc < NCH) && fon[chat[qc]] && (fmode[chat[qc]] != 2 || corr[fcond[chat[qc]]])
  }
}

/* bottom-up values of the subtree at `root` over done (vd) and achievable (va) */
inline evaluate(root) {
  qi = fend[root] - 1;
  do
  :: qi >= root ->
     if
     :: fk[qi] == 0 -> vd[qi] = 1; va[qi] = 1
     :: fk[qi] == 1 ->
        if
        :: fmode[qi] == 1 && !on_[fcond[qi]] -> vd[qi] = 1; va[qi] = 1
        :: else -> vd[qi] = (st[fref[qi]] == DONE); va[qi] = ach[fref[qi]]
        fi
     :: fk[qi] == 2 || fk[qi] == 3 ->
        vd[qi] = (fk[qi] == 2); va[qi] = (fk[qi] == 2);
        qj = qi + 1; cnt = 0;
        do
        :: qj < fend[qi] ->
           if
           :: fmode[qi] == 2 && !corr[fcond[qi]] && cnt > 0 -> skip
           :: else ->
              if
              :: fk[qi] == 2 -> vd[qi] = vd[qi] && vd[qj]; va[qi] = va[qi] && va[qj]
              :: else -> vd[qi] = vd[qi] || vd[qj]; va[qi] = va[qi] || va[qj]
              fi
           fi;
           cnt++; qj = fend[qj]
        :: else -> break
        od
     fi;
     qi--
  :: else -> break
  od
}

inline admissible(node) {
  found = 0;
  for (qa : 0 .. A-1) { who_ok(node, qa); found = found || ok }
}

/* achievable, in topological order
   (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals) */
inline achievable() {
  for (qt : 0 .. N-1) {
    qx = topo[qt];
    if
    :: !on_[qx] -> ach[qx] = 0
    :: st[qx] == DONE || st[qx] == RUNNING -> ach[qx] = 1   /* running: achievable (section 8) */
    :: st[qx] == FAILED -> ach[qx] = 0
    :: else -> admissible(qx); evaluate(froot[qx]); ach[qx] = found && va[froot[qx]]
    fi
  }
}

/* every formula's values (after achievable) */
inline values() {
  for (qx : 0 .. N-1) { if :: on_[qx] -> evaluate(froot[qx]) :: else -> skip fi }
}

/* Needed (docs/semantics.md#6-derived-sets-achievable-needed-discarded-ready-goals),
   dependents first; an undecided choice makes needed its achievable alternatives
   only (every one when none is) */
inline needed() {
  for (qx : 0 .. N-1) { need[qx] = 0; use[qx] = 0 }
  for (qi : 0 .. F-1) { live[qi] = 0 }
  goals_needed();
  qt = N - 1;
  do
  :: qt >= 0 ->
     qx = topo[qt];
     if
     :: need[qx] ->
        live[froot[qx]] = 1;
        for (qi : froot[qx] .. fend[froot[qx]] - 1) {
          if
          :: live[qi] && fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) ->
             if :: st[fref[qi]] == PENDING -> need[fref[qi]] = 1
                :: st[fref[qi]] == RUNNING -> use[fref[qi]] = 1   /* a running task still of use */
                :: else -> skip fi
          :: live[qi] && fon[qi] && fk[qi] == 2 ->
             qj = qi + 1; do :: qj < fend[qi] -> live[qj] = 1; qj = fend[qj] :: else -> break od
          :: live[qi] && fon[qi] && fk[qi] == 3 ->
             if
             :: fmode[qi] == 2 && !corr[fcond[qi]] -> live[qi + 1] = 1
             :: else ->
                qc = fch[qi]; any = 0;
                qj = qi + 1; do :: qj < fend[qi] -> any = any || va[qj]; qj = fend[qj] :: else -> break od;
                qj = qi + 1; cnt = 0;
                do
                :: qj < fend[qi] ->
                   live[qj] = (dec[qc] == cnt + 1) || (dec[qc] == 0 && (!any || va[qj]));
                   cnt++; qj = fend[qj]
                :: else -> break
                od
             fi
          :: else -> skip
          fi
        }
     :: else -> skip
     fi;
     qt--
  :: else -> break
  od
}

/* exclusive sets E(o,qi) and their entries
   (docs/semantics.md#3-choice-points-cones-exclusive-sets-equivalent-tasks) */
inline exclusive() {
  for (qc : 0 .. C-1) {
    for (qx : 0 .. N-1) { lab[qx] = 0; excl[qc * N + qx] = 0; entry[qc * N + qx] = 0 }
    if
    :: alive[qc] ->
       qj = chat[qc] + 1; cnt = 0;
       do
       :: qj < fend[chat[qc]] ->
          if
          :: fmode[chat[qc]] == 2 || fon[qj] ->
             for (qi : qj .. fend[qj] - 1) {
               if
               :: fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) -> lab[fref[qi]] = lab[fref[qi]] | (1 << cnt)
               :: else -> skip
               fi
             }
          :: else -> skip
          fi;
          cnt++; qj = fend[qj]
       :: else -> break
       od;
       /* the cones: labels flow to prerequisites */
       qt = N - 1;
       do
       :: qt >= 0 ->
          qx = topo[qt];
          if
          :: lab[qx] != 0 && on_[qx] ->
             for (qi : froot[qx] .. fend[froot[qx]] - 1) {
               if
               :: fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) -> lab[fref[qi]] = lab[fref[qi]] | lab[qx]
               :: else -> skip
               fi
             }
          :: else -> skip
          fi;
          qt--
       :: else -> break
       od;
       for (qx : 0 .. N-1) {
         if
         :: lab[qx] != 0 && (lab[qx] & (lab[qx] - 1)) == 0 ->
            alt = 0; do :: (lab[qx] >> alt) != 1 -> alt++ :: else -> break od;
            excl[qc * N + qx] = alt + 1
         :: else -> skip
         fi
       }
       for (qx : 0 .. N-1) {
         if
         :: excl[qc * N + qx] != 0 ->
            entry[qc * N + qx] = 1;
            for (qi : froot[qx] .. fend[froot[qx]] - 1) {
              if
              :: fon[qi] && fk[qi] == 1 && !(fmode[qi] == 1 && !on_[fcond[qi]]) && lab[fref[qi]] == (1 << (excl[qc * N + qx] - 1)) ->
                 entry[qc * N + qx] = 0
              :: else -> skip
              fi
            }
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

inline derive() { activate(); achievable(); values(); needed(); exclusive() }

/* may actor `who` take node `x` by name or kind (levels aside)? */
#define named_for(x, who) ((who_kind[x] == 0 && who_actor[x] == who) || who_kind[x] == 1)

/* the level rule for node `node` on human `hu`: ok = 1 when it holds; only
   equivalents that hu can take count (docs/semantics.md section 7) */
inline level_rule(node, hu) {
  ok = 1;
  for (qc : 0 .. C-1) {
    if
    :: alive[qc] && excl[qc * N + node] != 0 ->
       for (qx : 0 .. N-1) {
         if
         :: excl[qc * N + qx] != 0 && excl[qc * N + qx] != excl[qc * N + node] && entry[qc * N + qx] &&
            human_task[qx] && named_for(qx, hu) && need[qx] && ach[qx] && tlevel[node] < tlevel[qx] && tlevel[qx] <= level[hu] -> ok = 0
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* the paper's rule for node2 on human hu2 (a second copy, for team_rule): ok2 */
inline paper_rule2(node2, hu2) {
  ok2 = 1;
  for (qc2 : 0 .. C-1) {
    if
    :: alive[qc2] && excl[qc2 * N + node2] != 0 ->
       for (qx2 : 0 .. N-1) {
         if
         :: excl[qc2 * N + qx2] != 0 && excl[qc2 * N + qx2] != excl[qc2 * N + node2] && entry[qc2 * N + qx2] &&
            human_task[qx2] && named_for(qx2, hu2) && need[qx2] && ach[qx2] && tlevel[node2] < tlevel[qx2] && tlevel[qx2] <= level[hu2] -> ok2 = 0
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* the level rule across the team (docs/semantics.md#7-startable-and-the-level-rule):
   ok = 0 when a ready, needed, achievable equivalent of a higher level could start
   now on another free human whom the paper's rule lets take it (busy and held are
   fresh) */
inline team_rule(node, actor) {
  for (qc : 0 .. C-1) {
    if
    :: ok && alive[qc] && excl[qc * N + node] != 0 ->
       for (qx : 0 .. N-1) {
         if
         :: ok && excl[qc * N + qx] != 0 && excl[qc * N + qx] != excl[qc * N + node] && entry[qc * N + qx] &&
            human_task[qx] && need[qx] && ach[qx] && tlevel[node] < tlevel[qx] && st[qx] == PENDING &&
            vd[froot[qx]] && (held & tres[qx]) == 0 ->
            for (qb : 0 .. A-1) {
              if
              :: ok && qb != actor && a_human[qb] && busy[qb] == 0 ->
                 ok3 = (who_kind[qx] == 0 && who_actor[qx] == qb) || who_kind[qx] == 1;
                 ok3 = ok3 && present[qb] && level[qb] >= tlevel[qx];
                 if :: ok3 -> paper_rule2(qx, qb); if :: ok2 -> ok = 0 :: else -> skip fi :: else -> skip fi
              :: else -> skip
              fi
            }
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* the first startable node in scan order and its actor, or pick = NONE */
inline next_start() {
  pick = NONE;
  held = 0;
  for (qa : 0 .. A-1) { busy[qa] = 0 }
  for (qx : 0 .. N-1) {
    if :: st[qx] == RUNNING -> held = held | tres[qx]; busy[act[qx] - 1] = qx + 1 :: else -> skip fi
  }
  for (qt : 0 .. N-1) {
    qy = scan[qt];
    if
    :: pick == NONE && on_[qy] && st[qy] == PENDING && need[qy] && vd[froot[qy]] && (held & tres[qy]) == 0 ->
       for (qa : 0 .. A-1) {
         if
         :: pick == NONE && busy[qa] == 0 ->
            who_ok(qy, qa);
            if
            :: ok && a_human[qa] && !waive -> level_rule(qy, qa); team_rule(qy, qa)
            :: else -> skip
            fi;
            if :: ok -> pick = qy; pickact = qa :: else -> skip fi
         :: else -> skip
         fi
       }
    :: else -> skip
    fi
  }
}

/* start pick on pickact: the properties I1, I4, I5 first */
inline start_it() {
  assert(st[pick] == PENDING && on_[pick]);           /* I4 */
  assert(vd[froot[pick]]);                               /* I4: precedence on done */
  assert(present[pickact] && busy[pickact] == 0);        /* I4: actor */
  assert((held & tres[pick]) == 0);                      /* I4: resources */
  assert(need[pick]);                                    /* I1 */
  if :: a_human[pickact] && !waive -> level_rule(pick, pickact); team_rule(pick, pickact); assert(ok) /* I5 */ :: else -> skip fi;
  st[pick] = RUNNING; act[pick] = pickact + 1;
  /* the choices it is exclusive to, when they may be decided */
  for (qc : 0 .. C-1) {
    if
    :: alive[qc] && dec[qc] == 0 && excl[qc * N + pick] != 0 ->
       any = 0; qj = chat[qc] + 1; cnt = 0; found = 0;
       do
       :: qj < fend[chat[qc]] ->
          if :: fmode[chat[qc]] == 2 && !corr[fcond[chat[qc]]] && cnt > 0 -> skip
             :: else -> any = any || va[qj]; if :: cnt + 1 == excl[qc * N + pick] -> found = va[qj] :: else -> skip fi
          fi;
          cnt++; qj = fend[qj]
       :: else -> break
       od;
       if :: found || !any -> dec[qc] = excl[qc * N + pick] :: else -> skip fi
    :: else -> skip
    fi
  }
}

/* ---- one step: the environment's move (mv, mx), then schedule(); the only
   copy of the scheduler's code in the model */
byte mv, mx;          /* reset to 0 at the end of every step */
bit started;
hidden byte fnode, frest, flost, dofail, before, covered, sci;
hidden byte sc_present[NSC * A]; hidden byte sc_level[NSC * A];

/* The step as a phase machine, so that each piece of the scheduler's code
   appears once (SPIN bounds the size of a d_step):
   1 the move; 2 a completion's satisfied choices; 3 a failure; 4-5 normalize
   (choices satisfied or re-opened, in rounds); 6-7 I2; 8-9 schedule() (one
   start at a time, the level rule waived when nothing runs and nothing starts);
   10 the end of the step. `dv`: derive first, then go to phase `nx`. */
hidden byte ph, nx, dv;

inline step() {
  dofail = 0; ph = 1; dv = 0;
  do
  :: dv -> derive(); dv = 0; ph = nx
  :: !dv && ph == 0 -> break
  :: !dv && ph == 1 ->
     if
     :: mv == 9 ->
        printf("SCENARIO %d\n", mx);
        for (qa : 0 .. A-1) { present[qa] = sc_present[mx * A + qa]; start_present[qa] = present[qa]; level[qa] = sc_level[mx * A + qa] }
        started = 1; round = 0; dv = 1; nx = 5   /* start(): choices satisfied at once (`true | ...`) */
     :: mv == 1 -> printf("EVENT succeeded %d\n", mx); st[mx] = DONE; act[mx] = 0; dv = 1; nx = 2
     :: mv == 2 || mv == 3 ->
        if :: mv == 2 -> printf("EVENT restorable %d\n", mx) :: else -> printf("EVENT non_restorable %d\n", mx) fi;
        fnode = mx; frest = (mv == 2); flost = 0; dofail = 1; dv = 1; nx = 3
     :: mv == 4 ->
        printf("EVENT lost %d\n", mx);
        present[mx] = 0; qy = NONE;
        for (qx : 0 .. N-1) { if :: st[qx] == RUNNING && act[qx] == mx + 1 -> qy = qx :: else -> skip fi }
        if :: qy != NONE -> fnode = qy; frest = 1; flost = 1; dofail = 1; dv = 1; nx = 3
           :: else -> round = 0; dv = 1; nx = 5
        fi
     fi
  :: !dv && ph == 2 ->
     /* pending dependents of mx: their undecided choices satisfied on the done set */
     for (qc : 0 .. C-1) {
       if
       :: alive[qc] && dec[qc] == 0 && st[chowner[qc]] == PENDING ->
          found = 0;
          for (qi : froot[chowner[qc]] .. fend[froot[chowner[qc]]] - 1) {
            if :: fon[qi] && fk[qi] == 1 && fref[qi] == mx && !(fmode[qi] == 1 && !on_[fcond[qi]]) -> found = 1 :: else -> skip fi
          }
          if
          :: found ->
             qj = chat[qc] + 1; cnt = 0; alt = 0;
             do
             :: qj < fend[chat[qc]] ->
                if :: fmode[chat[qc]] == 2 && !corr[fcond[chat[qc]]] && cnt > 0 -> skip
                   :: else -> if :: alt == 0 && vd[qj] -> alt = cnt + 1 :: else -> skip fi
                fi;
                cnt++; qj = fend[qj]
             :: else -> break
             od;
             if :: alt != 0 -> dec[qc] = alt :: else -> skip fi
          :: else -> skip
          fi
       :: else -> skip
       fi
     }
     dv = 1; nx = 8
  :: !dv && ph == 3 ->
     /* docs/semantics.md#9-recovery: restore and retry, correct around, or fail
        (flost: the actor left) */
     before = GOAL_ACH;
     covered = !flost && ((frest && has_restore[fnode]) || (!frest && has_correct[fnode]));
     act[fnode] = 0;
     failures++;
     if :: flost -> lostf++ :: else -> skip fi;
     if
     :: failures <= K && frest && (flost || fails[fnode] < retries[fnode]) ->
        if :: !flost -> fails[fnode]++ :: else -> skip fi;
        st[fnode] = PENDING;
        if :: has_restore[fnode] -> rest[fnode]++ :: else -> skip fi
     :: else ->
        st[fnode] = FAILED;
        if
        :: failures <= K && has_correct[fnode] ->
           /* the users' refs to fnode become fnode | last-correct, decided for the correction */
           for (qc : 0 .. C-1) { if :: chcorr[qc] == fnode && fon[chat[qc]] -> dec[qc] = 2 :: else -> skip fi }
           corr[fnode] = 1
        :: else -> skip
        fi
     fi;
     round = 0; dv = 1; nx = 5
  :: !dv && ph == 5 ->
     /* one round of normalize (derived data is fresh) */
     changed = 0;
     for (qc : 0 .. C-1) {
       if
       :: alive[qc] && st[chowner[qc]] == PENDING ->
          qj = chat[qc] + 1; cnt = 0; found = 0; alt = 0;
          do
          :: qj < fend[chat[qc]] ->
             if :: fmode[chat[qc]] == 2 && !corr[fcond[chat[qc]]] && cnt > 0 -> skip
                :: else ->
                   if
                   :: dec[qc] == 0 && !found && vd[qj] -> found = 1; alt = cnt + 1
                   :: dec[qc] != 0 && !found && va[qj] -> found = 1; alt = cnt + 1
                   :: else -> skip
                   fi
             fi;
             cnt++; qj = fend[qj]
          :: else -> break
          od;
          if
          :: dec[qc] == 0 && found -> dec[qc] = alt; changed = 1
          :: dec[qc] != 0 && found ->
             qj = chat[qc] + 1; cnt = 0; any = 0;
             do :: qj < fend[chat[qc]] -> if :: cnt + 1 == dec[qc] -> any = va[qj] :: else -> skip fi; cnt++; qj = fend[qj]
                :: else -> break od;
             if :: !any -> dec[qc] = 0; changed = 1 :: else -> skip fi   /* re-opened: undecided again */
          :: else -> skip
          fi
       :: else -> skip
       fi
     }
     if
     :: changed && round < C -> round++; dv = 1; nx = 5
     :: else -> if :: dofail -> ph = 6 :: else -> dv = 1; nx = 8 fi
     fi
  :: !dv && ph == 6 ->
     /* I2 applies to a failure event whose recovery path (restore for a restorable
        one, correct for the other) exists and is admissible in the scenario */
     for (qx : 0 .. N-1) {
       if
       :: covered && serves[qx] == fnode && ((frest && condk[qx] == 1 && copyk[qx] == 1) || (!frest && condk[qx] == 2)) ->
          admissible(qx); covered = covered && found
       :: else -> skip
       fi
     }
     dv = 1; nx = 7
  :: !dv && ph == 7 ->
     i2bad = before && covered && !GOAL_ACH;
     assert(!i2bad);                                   /* I2 */
     waive = 0; ph = 9
  :: !dv && ph == 8 -> waive = 0; ph = 9
  :: !dv && ph == 9 ->
     /* docs/semantics.md#10-abandoned-tasks: running tasks of no more use are abandoned
        (derived data is fresh) */
     for (qx : 0 .. N-1) {
       if :: st[qx] == RUNNING && !use[qx] -> printf("ABANDON %d\n", qx); st[qx] = PENDING; act[qx] = 0 :: else -> skip fi
     }
     next_start();
     if
     :: pick != NONE -> start_it(); waive = 0; dv = 1; nx = 9
     :: else ->
        cnt = 0; for (qx : 0 .. N-1) { if :: st[qx] == RUNNING -> cnt++ :: else -> skip fi };
        if :: cnt == 0 && !waive -> waive = 1 :: else -> ph = 10 fi
     fi
  :: !dv && ph == 10 ->
     fin = GOAL_DONE;
     cnt = 0; for (qx : 0 .. N-1) { if :: st[qx] == RUNNING -> cnt++ :: else -> skip fi };
     ended = (cnt == 0);
     if
     :: ended -> assert(fin || !GOAL_ACH); /* I3: no deadlock */ assert(fin) /* I7: resilience */
     :: else -> skip
     fi;
     /* which running tasks the environment may fail non-restorably
        (docs/semantics.md#12-the-environment-of-verification):
        those with a correct path, and those the job can finish without */
     for (qy : 0 .. N-1) {
       ok = 0;
       if
       :: st[qy] == RUNNING && has_correct[qy] -> ok = 1
       :: st[qy] == RUNNING && !has_correct[qy] -> st[qy] = FAILED; achievable(); ok = GOAL_ACH; st[qy] = RUNNING
       :: else -> skip
       fi;
       nrok[qy] = ok
     }
     ph = 0
  od;
  mv = 0; mx = 0
}

