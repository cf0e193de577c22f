//! Smoothness of transitions (joint acceleration and foot skating), compared with the unedited
//! source clips.
